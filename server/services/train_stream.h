// train_stream.h — Learner.StreamTrain, a gRPC callback reactor per call.
//
//   TrainingPool pool(8);
//   TrainStreams streams(sessions, store, metrics, pool);
//   return streams.Open(context, caller);   // in LearnerService::StreamTrain
//   ...
//   streams.StopAll();                      // the server is stopping
//
// Each call is a QueuedStream (queued_stream.h: the server's one threading model for streams):
// its reactions only move messages, and the training (validation, the durable append, OLDEX and
// ITI) runs on the TrainingPool, one job per stream at a time, which takes every request queued
// so far, up to kMaxTakenAtOnce (so a pipelining client gets many requests into one commit), and
// answers each request with one acknowledgement, written in order once it is durable.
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
// Lifetime: the Sessions, Store, Metrics and TrainingPool must outlive the TrainStreams, which
// must outlive every call (the grpc::Server is shut down first).  Thread-safe.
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

  TrainStreams(Sessions& sessions, Store& store, Metrics& metrics, RefusalLog& refusals,
               TrainingPool& pool);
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
  RefusalLog& refusals_;
  std::mutex mu_;
  std::set<TrainStream*> live_;
  bool stopping_ = false;
  TrainingPool& pool_;
};

}  // namespace oldex::server
