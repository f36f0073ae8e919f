// sessions.h — every session the server hosts, rebuilt from the store on start-up.
//
// Thread safety: all methods may be called from any thread.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "oldex/v1/admin.pb.h"
#include "server/session.h"

namespace oldex::server {

class Sessions {
 public:
  // checkpoint_every: see Session (trained sequences between a session's checkpoints).
  Sessions(Store& store, Limits limits, std::uint64_t checkpoint_every = 0)
      : store_(store), limits_(limits), checkpoint_every_(checkpoint_every) {}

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
  absl::StatusOr<std::shared_ptr<Session>> Get(const std::string& name) const;  // NOT_FOUND
  std::vector<std::shared_ptr<Session>> List() const;
  absl::Status Delete(const std::string& name);

  // Export writes the session's configuration and log; Import creates a session from one, which
  // rebuilds the same contexts and trees (OLDEX and ITI are deterministic).
  absl::StatusOr<v1::SessionExport> Export(const std::string& name) const;
  absl::StatusOr<std::shared_ptr<Session>> Import(const v1::SessionExport& data,
                                                  const std::string& rename_to);

  // CloseAll wakes every event watcher (server stopping).
  void CloseAll();

 private:
  // LoadOne rebuilds one stored session (checkpoint, then the log after it).
  absl::StatusOr<std::shared_ptr<Session>> LoadOne(const StoredSession& stored);

  Store& store_;
  const Limits limits_;
  const std::uint64_t checkpoint_every_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<Session>> by_name_;
};

}  // namespace oldex::server
