// postgres_store.h — the Store in PostgreSQL (libpq), for several servers sharing one
// database (issue: scale-out).  Same contract as SqliteStore (store.h):
//
//   auto store = PostgresStore::Open("postgresql://oldex@db.lab:5432/oldex");
//
// - Acknowledged = committed: every write is a transaction the server has confirmed
//   (synchronous_commit as the database is configured; PostgreSQL's default waits for the WAL
//   flush).
// - Group commit (group_commit.h): concurrent Append calls share one transaction, and all their
//   records go in ONE statement (unnest of parallel arrays, in order), so a batch costs one
//   round trip whatever its size.  Sessions are checked first; a job for an unknown session
//   gets NOT_FOUND and the others are committed.
// - Positions are a bigserial: they increase along each session's log because one writer at a
//   time appends to a session (one server per session; replicas need a lease for that).
// - Schema: table oldex_schema holds the version; migrations run under an advisory lock so
//   servers starting together migrate once.  A database with other tables but no oldex_schema
//   is not an oldex store (FAILED_PRECONDITION, nothing written); a newer version too.
//
// Errors: UNAVAILABLE when the database cannot be reached or a statement fails for I/O (the
// connection is re-established on the next call), NOT_FOUND / ALREADY_EXISTS as store.h says.
// Thread-safe: one connection, one user at a time.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include "server/store/group_commit.h"
#include "server/store/store.h"

struct pg_conn;

namespace oldex::server {

class PostgresStore final : public Store {
 public:
  static constexpr int kSchemaVersion = 1;

  // Open connects (a libpq connection string or postgresql:// URI) and migrates.
  static absl::StatusOr<std::unique_ptr<PostgresStore>> Open(const std::string& conninfo);
  ~PostgresStore() override;

  absl::StatusOr<StoredSession> CreateSession(const std::string& name, const std::string& config,
                                              std::int64_t created_unix_ms) override;
  absl::StatusOr<std::vector<StoredSession>> ListSessions() override;
  absl::Status DeleteSession(std::int64_t session) override;
  absl::StatusOr<AppendResult> Append(std::int64_t session,
                                      const std::vector<AppendItem>& items) override;
  absl::Status ReadLog(std::int64_t session, std::int64_t after,
                       const std::function<absl::Status(const LogRecord&)>& visit) override;
  absl::Status SaveCheckpoint(std::int64_t session, const Checkpoint& checkpoint) override;
  absl::StatusOr<std::optional<Checkpoint>> LoadCheckpoint(std::int64_t session) override;

 private:
  PostgresStore(pg_conn* conn, std::string conninfo, std::string where)
      : conn_(conn), conninfo_(std::move(conninfo)), where_(std::move(where)) {}
  absl::Status Migrate();
  // Connected re-establishes a broken connection; caller holds mu_.
  absl::Status Connected();
  void CommitBatch(const std::vector<AppendJob*>& jobs);

  GroupCommit commits_{1024};
  std::mutex mu_;  // the connection
  pg_conn* conn_;
  const std::string conninfo_;
  const std::string where_;  // host:port/db, for messages (never the password)
};

}  // namespace oldex::server
