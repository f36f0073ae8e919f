// sessions.h — every session the server hosts, rebuilt from the store on start-up.
//
// Several servers on one shared store (Store::shared(), PostgreSQL): each session is served by
// the one server holding its lease (store.h).  This server loads the sessions whose lease it
// can take, takes a free or expired lease when a call names that session (takeover: the
// session is rebuilt from the store, checkpoint and log), renews its leases every third of
// their time to live and drops a session whose lease it lost; a call for a session another
// server holds gets OwnedElsewhere (FAILED_PRECONDITION with the holder's address, redirect.h).
// Appends are fenced by the store, so a server that lost a lease cannot write.  With a store
// that is not shared, every lease is granted and none of this shows.
//
// Thread safety: all methods may be called from any thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "oldex/v1/admin.pb.h"
#include "server/security/rate_limits.h"
#include "server/sessions/session.h"

namespace oldex::server {

// LeaseOptions: this server's identity for leases.
struct LeaseOptions {
  std::string owner = "oldex-server";  // unique per server process
  std::string address;                 // where clients reach this server
  std::chrono::milliseconds ttl{10000};
};

class Sessions {
 public:
  // checkpoint_every: see Session (trained sequences between a session's checkpoints).
  Sessions(Store& store, Limits limits, std::uint64_t checkpoint_every = 0,
           LeaseOptions leases = {})
      : store_(store),
        limits_(limits),
        rates_(limits.rates),
        checkpoint_every_(checkpoint_every),
        leases_(leases) {}

  // rates: the per-connection and per-session rate limits every service applies.
  RateLimits& rates() { return rates_; }
  ~Sessions();

  // SetAddress sets where clients reach this server (known once it listens); call it before
  // Load and StartRenewing.
  void SetAddress(const std::string& address);
  // StartRenewing renews this server's leases in the background until StopAndRelease.
  void StartRenewing();
  // StopAndRelease stops renewing and gives every lease up (server stopping, after the last
  // call and the checkpoints), so another server can take the sessions at once.
  void StopAndRelease();

  // Load rebuilds every stored session from its checkpoint and the log after it (the whole log
  // when it has none, or one that cannot be restored: that is logged and costs only time); a
  // session whose log cannot be replayed is an error naming it (the store is left as it is).
  absl::Status Load();

  // CheckpointAll writes every session's checkpoint (server stopping, after the last call),
  // so the next start replays nothing.  The first failure is returned; the rest are tried.
  absl::Status CheckpointAll();

  // Create: INVALID_ARGUMENT for a bad name or configuration, ALREADY_EXISTS for a name in use.
  absl::StatusOr<std::shared_ptr<Session>> Create(const std::string& name,
                                                  const v1::SessionConfig& config);
  // Get: NOT_FOUND; OwnedElsewhere for a session another server serves.
  absl::StatusOr<std::shared_ptr<Session>> Get(const std::string& name);
  std::vector<std::shared_ptr<Session>> List() const;
  // Count is List().size() without copying the list.
  std::size_t Count() const;
  absl::Status Delete(const std::string& name);

  // Export writes the session's configuration and log; Import creates a session from one, which
  // rebuilds the same contexts and trees (OLDEX and ITI are deterministic).
  absl::StatusOr<v1::SessionExport> Export(const std::string& name);
  absl::StatusOr<std::shared_ptr<Session>> Import(const v1::SessionExport& data,
                                                  const std::string& rename_to);

  // CloseAll wakes every event watcher (server stopping).
  void CloseAll();

 private:
  // LoadOne rebuilds one stored session (checkpoint, then the log after it).
  absl::StatusOr<std::shared_ptr<Session>> LoadOne(const StoredSession& stored);
  // Lease takes (or renews) the lease of a stored session: OK when this server holds it,
  // OwnedElsewhere when another does.
  absl::Status TakeLease(const StoredSession& stored);
  void RenewLoop();

  Store& store_;
  const Limits limits_;
  RateLimits rates_;
  const std::uint64_t checkpoint_every_;
  LeaseOptions leases_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Session>> by_name_;
  std::mutex renew_mu_;
  std::condition_variable renew_cv_;
  bool renewing_ = false;
  std::thread renewer_;
};

}  // namespace oldex::server
