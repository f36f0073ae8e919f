// train_stream.h — Learner.StreamTrain as a gRPC callback reactor per call.
//
//   TrainStreams streams(sessions, store, metrics, /*threads=*/8);
//   return streams.Open(context, caller);   // in LearnerService::StreamTrain
//   ...
//   streams.StopAll();                      // the server is stopping
//
// A stream's reactions only move messages: a read queues the request and reads the next; the
// training (validation, the durable append, OLDEX and ITI) runs on a TrainingPool thread, one
// job per stream at a time, which takes every request queued so far (so a pipelining client
// gets many requests into one commit) and queues one acknowledgement per request, written in
// order once each is durable.  One read and one write are in flight at most.
//
// Back-pressure, never refusal: with kMaxUnanswered requests read and not yet acknowledged, or
// over the connection's or session's rate (rate_limits.h), the stream is not read, and HTTP/2
// flow control slows the client down.
//
// A request that is refused (bad input, no such session, not allowed, over the backlog) ends
// the call with its status after the acknowledgements already due are written; the requests
// read after it are not trained (the client sends them again).  StopAll ends every stream with
// UNAVAILABLE once the job in hand is done: what was acknowledged is stored, and the client
// reconnects and re-sends the rest.
//
// Lifetime: the Sessions, Store and Metrics must outlive the TrainStreams, which must outlive
// every call (the grpc::Server is shut down first).  Thread-safe.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cstddef>
#include <mutex>
#include <set>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "oldex/v1/learner.grpc.pb.h"
#include "server/security/auth.h"
#include "server/services/metrics.h"
#include "server/sessions/sessions.h"
#include "server/sessions/training_pool.h"

namespace oldex::server {

// MayTrain: `p` may train `r`: write access to its session and, with a robot token, only
// sequences of its own robot.
absl::Status MayTrain(const Principal& p, const v1::TrainRequest& r, const char* method);

class TrainStream;

class TrainStreams {
 public:
  static constexpr std::size_t kMaxTakenAtOnce = 256;  // requests one training job takes
  static constexpr std::size_t kMaxUnanswered = 1024;  // read, not yet acknowledged

  // REQUIRES: threads >= 1.
  TrainStreams(Sessions& sessions, Store& store, Metrics& metrics, std::size_t threads);
  ~TrainStreams();

  // Open: the reactor serving a new StreamTrain call by `caller` (it deletes itself when done);
  // when `caller` is an error (not ready, not authenticated), the call ends with it at once.
  grpc::ServerBidiReactor<v1::TrainRequest, v1::TrainResponse>* Open(
      grpc::CallbackServerContext* context, absl::StatusOr<Principal> caller);
  // StopAll ends every live stream with UNAVAILABLE and refuses new ones.
  void StopAll();

 private:
  friend class TrainStream;
  void Forget(TrainStream* stream);

  Sessions& sessions_;
  Store& store_;
  Metrics& metrics_;
  std::mutex mu_;
  std::set<TrainStream*> live_;
  bool stopping_ = false;
  TrainingPool pool_;  // last: its threads stop before the rest goes
};

}  // namespace oldex::server
