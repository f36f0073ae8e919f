// SqliteStore on a real file: durability contract, duplicates, group commit, migrations and
// refusing files that are not its own.
#include "server/store/sqlite_store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <thread>

#include "tests/testing/scratch_dir.h"

namespace oldex::server {
namespace {

using Store = oldex::testing::ScratchDir;

std::vector<LogRecord> Log(SqliteStore& s, std::int64_t session, std::int64_t after = 0) {
  std::vector<LogRecord> out;
  EXPECT_TRUE(s.ReadLog(session, after, [&](const LogRecord& r) {
                 out.push_back(r);
                 return absl::OkStatus();
               }).ok());
  return out;
}

TEST_F(Store, AppendsInOrderSkipsDuplicatesAndSurvivesReopening) {
  const std::string path = (dir_ / "oldex.db").string();
  std::int64_t id;
  {
    auto s = SqliteStore::Open(path);
    ASSERT_TRUE(s.ok()) << s.status();
    auto session = (*s)->CreateSession("a", "cfg", 7);
    ASSERT_TRUE(session.ok());
    id = session->id;
    EXPECT_EQ((*s)->CreateSession("a", "x", 8).status().code(), absl::StatusCode::kAlreadyExists);
    auto fresh = (*s)->Append(id, {{{{"r1", 1, "p1"}, {"r1", 2, "p2"}, {"r1", 1, "again"}}, 1}});
    ASSERT_TRUE(fresh.ok());
    EXPECT_EQ(fresh->fresh, (std::vector<std::vector<bool>>{{true, true, false}}));
    // The same id from another robot is another sequence; ids use all 64 bits.  Items keep
    // their order.
    fresh = (*s)->Append(id, {{{{"r2", 1, "p3"}}, 0}, {{{"r2", ~0ull, "p4"}, {"r1", 2, "p"}}, 0}});
    ASSERT_TRUE(fresh.ok());
    EXPECT_EQ(fresh->fresh, (std::vector<std::vector<bool>>{{true}, {true, false}}));
  }
  auto s = SqliteStore::Open(path);
  ASSERT_TRUE(s.ok());
  const auto log = Log(**s, id);
  ASSERT_EQ(log.size(), 5u);
  EXPECT_EQ(log[0].sequence->payload, "p1");
  EXPECT_EQ(log[1].sequence->payload, "p2");
  EXPECT_EQ(log[2].end_iteration, 1);
  EXPECT_EQ(log[3].sequence->robot_id, "r2");
  EXPECT_EQ(log[4].sequence->sequence_id, ~0ull);
  for (std::size_t i = 1; i < log.size(); ++i) EXPECT_LT(log[i - 1].position, log[i].position);
  // Reading after a position gives the tail.
  const auto tail = Log(**s, id, log[2].position);
  ASSERT_EQ(tail.size(), 2u);
  EXPECT_EQ(tail[0].position, log[3].position);
  auto sessions = (*s)->ListSessions();
  ASSERT_TRUE(sessions.ok());
  ASSERT_EQ(sessions->size(), 1u);
  EXPECT_EQ((*sessions)[0].config, "cfg");
  EXPECT_EQ((*sessions)[0].created_unix_ms, 7);
}

TEST_F(Store, AppendReportsTheLastPositionItStored) {
  auto s = SqliteStore::Open((dir_ / "oldex.db").string());
  ASSERT_TRUE(s.ok());
  const std::int64_t id = (*s)->CreateSession("a", "", 0)->id;
  auto first = (*s)->Append(id, {{{{"r", 1, "p"}, {"r", 2, "p"}}, 0}});
  ASSERT_TRUE(first.ok());
  const auto log = Log(**s, id);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(first->last_position, log[1].position);
  // Only duplicates: nothing stored, no position.
  auto again = (*s)->Append(id, {{{{"r", 2, "p"}}, 0}});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->last_position, 0);
  // A duplicate followed by an iteration end: the end's position.
  auto end = (*s)->Append(id, {{{{"r", 1, "p"}}, 1}});
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->last_position, Log(**s, id).back().position);
}

TEST_F(Store, CheckpointsAreReplacedReadBackAndDeletedWithTheirSession) {
  const std::string path = (dir_ / "oldex.db").string();
  std::int64_t id;
  {
    auto s = SqliteStore::Open(path);
    ASSERT_TRUE(s.ok());
    id = (*s)->CreateSession("a", "", 0)->id;
    auto none = (*s)->LoadCheckpoint(id);
    ASSERT_TRUE(none.ok());
    EXPECT_FALSE(none->has_value());
    ASSERT_TRUE((*s)->SaveCheckpoint(id, {5, "first"}).ok());
    ASSERT_TRUE((*s)->SaveCheckpoint(id, {9, std::string("sec\0nd", 6)}).ok());
    EXPECT_EQ((*s)->SaveCheckpoint(id + 1, {1, "x"}).code(), absl::StatusCode::kNotFound);
  }
  auto s = SqliteStore::Open(path);
  ASSERT_TRUE(s.ok());
  auto back = (*s)->LoadCheckpoint(id);
  ASSERT_TRUE(back.ok() && back->has_value());
  EXPECT_EQ((*back)->position, 9);
  EXPECT_EQ((*back)->payload, std::string("sec\0nd", 6));
  ASSERT_TRUE((*s)->DeleteSession(id).ok());
  back = (*s)->LoadCheckpoint(id);
  ASSERT_TRUE(back.ok());
  EXPECT_FALSE(back->has_value());
}

TEST_F(Store, MigratesAVersionOneStoreKeepingItsLog) {
  const std::string path = (dir_ / "v1.db").string();
  {
    // A store as oldex with schema version 1 wrote it.
    sqlite3* db;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const char* v1 =
        "CREATE TABLE sessions (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL UNIQUE,"
        " config BLOB NOT NULL, created_unix_ms INTEGER NOT NULL);"
        "CREATE TABLE observations (seq INTEGER PRIMARY KEY AUTOINCREMENT,"
        " session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE, robot_id TEXT,"
        " sequence_id INTEGER, end_iteration INTEGER, payload BLOB,"
        " UNIQUE (session_id, robot_id, sequence_id));"
        "CREATE INDEX observations_by_session ON observations (session_id, seq);"
        "INSERT INTO sessions VALUES (1, 'old', 'cfg', 3);"
        "INSERT INTO observations (session_id, robot_id, sequence_id, payload)"
        " VALUES (1, 'r', 4, 'p');"
        "PRAGMA user_version=1;";
    ASSERT_EQ(sqlite3_exec(db, v1, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  auto s = SqliteStore::Open(path);
  ASSERT_TRUE(s.ok()) << s.status();
  const auto log = Log(**s, 1);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].sequence->payload, "p");
  EXPECT_TRUE((*s)->SaveCheckpoint(1, {log[0].position, "state"}).ok());
}

TEST_F(Store, ConcurrentAppendsAllCommitAndOneFailureFailsOnlyItself) {
  auto s = SqliteStore::Open((dir_ / "oldex.db").string());
  ASSERT_TRUE(s.ok());
  const std::int64_t id = (*s)->CreateSession("a", "", 0)->id;
  constexpr int kThreads = 16, kEach = 50;
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kEach; ++i) {
        // Thread 0 also appends to a session that does not exist, in between.
        if (t == 0 && i % 10 == 0) {
          auto bad = (*s)->Append(id + 100, {{{{"x", 1, "x"}}, 0}});
          EXPECT_EQ(bad.status().code(), absl::StatusCode::kNotFound);
        }
        auto ok = (*s)->Append(
            id, {{{{"r" + std::to_string(t), static_cast<std::uint64_t>(i), "p"}}, 0}});
        if (!ok.ok()) ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(Log(**s, id).size(), static_cast<std::size_t>(kThreads * kEach));
}

TEST_F(Store, DeletingASessionDeletesItsLog) {
  auto s = SqliteStore::Open((dir_ / "oldex.db").string());
  ASSERT_TRUE(s.ok());
  const std::int64_t id = (*s)->CreateSession("a", "", 0)->id;
  ASSERT_TRUE((*s)->Append(id, {{{{"r", 1, "p"}}, 1}}).ok());
  ASSERT_TRUE((*s)->DeleteSession(id).ok());
  EXPECT_TRUE(Log(**s, id).empty());
  EXPECT_EQ((*s)->DeleteSession(id).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ((*s)->Append(id, {{{{"r", 2, "p"}}, 0}}).status().code(), absl::StatusCode::kNotFound);
}

TEST_F(Store, RefusesFilesThatAreNotItsOwnAndNewerSchemas) {
  const std::string foreign = (dir_ / "foreign.db").string();
  {
    sqlite3* db;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE t (x)", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  auto s = SqliteStore::Open(foreign);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.status().message().find("not an oldex store"), std::string::npos) << s.status();

  const std::string newer = (dir_ / "newer.db").string();
  ASSERT_TRUE(SqliteStore::Open(newer).ok());
  {
    sqlite3* db;
    ASSERT_EQ(sqlite3_open(newer.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version=99", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  s = SqliteStore::Open(newer);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.status().message().find("schema version 99"), std::string::npos) << s.status();

  const std::string text = Write("notes.txt", std::string(5000, 'n')).string();
  s = SqliteStore::Open(text);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(oldex::testing::ReadFile(text), std::string(5000, 'n'));
}

}  // namespace
}  // namespace oldex::server
