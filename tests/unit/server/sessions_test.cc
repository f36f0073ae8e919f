// Sessions without processes or sockets: every session of a real SQLite file, created, found,
// deleted, exported and imported, and rebuilt at start-up from checkpoints and the log.
#include "server/sessions/sessions.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "tests/testing/paper_requests.h"
#include "tests/testing/sqlite_scratch.h"

namespace oldex::server {
namespace {

class SessionsTest : public testing::SqliteScratch {
 protected:
  void SetUp() override {
    SqliteScratch::SetUp();
    if (HasFatalFailure()) return;
    sessions_ = std::make_unique<Sessions>(*store_, Limits{});
  }
  void TearDown() override {
    sessions_.reset();
    SqliteScratch::TearDown();
  }
  // Trains the paper's repetitions [0, n) (seed 1) into `session`.  Repetitions trained before
  // are sent again and acknowledged as duplicates (a retry), so Train(s, 8) after Train(s, 4)
  // adds repetitions 4..7.
  void Train(Session& session, std::size_t n) {
    const auto requests = testing::PaperIterations(session.name(), {.seed = 1});
    ASSERT_LE(n, requests.size());
    for (std::size_t i = 0; i < n; ++i) {
      const auto trained = session.Train(requests[i], *store_);
      ASSERT_TRUE(trained.ok()) << trained.status();
    }
  }
  // Restarted: the sessions as a server starting on the same store finds them.
  std::unique_ptr<Sessions> Restarted() {
    auto again = std::make_unique<Sessions>(*store_, Limits{});
    const absl::Status loaded = again->Load();
    EXPECT_TRUE(loaded.ok()) << loaded;
    return again;
  }
  // ExpectSameModels: the same contexts with equal trees, after the same iterations.
  static void ExpectSameModels(const Session& got, const Session& want) {
    const auto a = want.snapshot(), b = got.snapshot();
    EXPECT_EQ(b->iterations_ended, a->iterations_ended);
    EXPECT_EQ(b->sequences, a->sequences);
    ASSERT_EQ(b->models->contexts.size(), a->models->contexts.size());
    for (std::size_t c = 0; c < a->models->contexts.size(); ++c) {
      EXPECT_TRUE(*b->models->contexts[c].tree == *a->models->contexts[c].tree) << "context " << c;
    }
    EXPECT_EQ(b->models->by_configuration, a->models->by_configuration);
  }

  std::unique_ptr<Sessions> sessions_;
};

TEST_F(SessionsTest, CreateGetListDelete) {
  ASSERT_TRUE(sessions_->Create("b", {}).ok());
  ASSERT_TRUE(sessions_->Create("a", {}).ok());
  const auto again = sessions_->Create("a", {});
  EXPECT_EQ(again.status().code(), absl::StatusCode::kAlreadyExists) << again.status();
  std::vector<std::string> names;
  for (const auto& s : sessions_->List()) names.push_back(s->name());
  EXPECT_EQ(names, (std::vector<std::string>{"a", "b"}));
  const auto a = sessions_->Get("a");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ((*a)->config().frames_per_sequence(), 15u);  // normalised: the default written in
  ASSERT_TRUE(sessions_->Delete("a").ok());
  EXPECT_EQ(sessions_->Get("a").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(sessions_->Delete("a").code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE((*a)->closed());  // its event watchers are woken for good
  // Gone from the store too.
  std::vector<std::string> after;
  for (const auto& s : Restarted()->List()) after.push_back(s->name());
  EXPECT_EQ(after, (std::vector<std::string>{"b"}));
}

TEST_F(SessionsTest, CreateRefusesABadNameOrConfiguration) {
  EXPECT_EQ(sessions_->Create("", {}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(sessions_->Create("with space", {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  v1::SessionConfig bad;
  bad.set_frames_per_sequence(1001);
  const auto created = sessions_->Create("s", bad);
  EXPECT_EQ(created.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(created.status().message(), "config.frames_per_sequence is 1001; at most 1000");
  EXPECT_TRUE(sessions_->List().empty());  // nothing kept
}

// Start-up without checkpoints: each session is rebuilt from its whole log.
TEST_F(SessionsTest, LoadRebuildsEverySessionFromItsLog) {
  auto s = sessions_->Create("s", {});
  ASSERT_TRUE(s.ok());
  Train(**s, 8);
  const auto restarted = Restarted();
  const auto again = restarted->Get("s");
  ASSERT_TRUE(again.ok()) << again.status();
  ExpectSameModels(**again, **s);
}

// Load takes a checkpoint's state and replays only the log after it.  The checkpoint written
// after 4 repetitions is put back at the log's end, so a server that replayed the whole log
// would show 8 iterations; one that used the checkpoint shows 4.
TEST_F(SessionsTest, LoadStartsFromTheCheckpointAndReplaysOnlyTheLogAfterIt) {
  auto s = sessions_->Create("s", {});
  ASSERT_TRUE(s.ok());
  Train(**s, 4);
  ASSERT_TRUE(sessions_->CheckpointAll().ok());
  const auto at4 = store_->LoadCheckpoint((*s)->id());
  ASSERT_TRUE(at4.ok() && at4->has_value());
  Train(**s, 8);
  ASSERT_TRUE(sessions_->CheckpointAll().ok());
  const auto at8 = store_->LoadCheckpoint((*s)->id());
  ASSERT_TRUE(at8.ok() && at8->has_value());
  EXPECT_GT((*at8)->position, (*at4)->position);
  // The checkpoint at the log's end restores all 8 repetitions.
  {
    const auto restarted = Restarted();
    const auto again = restarted->Get("s");
    ASSERT_TRUE(again.ok()) << again.status();
    ExpectSameModels(**again, **s);
  }
  Checkpoint moved = **at4;
  moved.position = (*at8)->position + 1;  // beyond every record: nothing after it
  ASSERT_TRUE(store_->SaveCheckpoint((*s)->id(), moved).ok());
  const auto restarted = Restarted();
  const auto again = restarted->Get("s");
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ((*again)->snapshot()->iterations_ended, 4);
}

// A checkpoint that cannot be restored costs only time: the whole log is replayed instead.
TEST_F(SessionsTest, AnUnreadableCheckpointFallsBackToTheWholeLog) {
  auto s = sessions_->Create("s", {});
  ASSERT_TRUE(s.ok());
  Train(**s, 6);
  ASSERT_TRUE(store_->SaveCheckpoint((*s)->id(), Checkpoint{1, "not a checkpoint"}).ok());
  const auto restarted = Restarted();
  const auto again = restarted->Get("s");
  ASSERT_TRUE(again.ok()) << again.status();
  ExpectSameModels(**again, **s);
}

// Export then Import under another name rebuilds the same contexts and trees.
TEST_F(SessionsTest, AnImportedExportHasTheSameModels) {
  auto s = sessions_->Create("s", {});
  ASSERT_TRUE(s.ok());
  Train(**s, 8);
  const auto exported = sessions_->Export("s");
  ASSERT_TRUE(exported.ok()) << exported.status();
  const auto imported = sessions_->Import(*exported, "copy");
  ASSERT_TRUE(imported.ok()) << imported.status();
  EXPECT_EQ((*imported)->name(), "copy");
  ExpectSameModels(**imported, **s);
  EXPECT_EQ(sessions_->Import(*exported, "copy").status().code(), absl::StatusCode::kAlreadyExists);
}

}  // namespace
}  // namespace oldex::server
