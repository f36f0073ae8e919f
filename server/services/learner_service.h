// learner_service.h — oldex.v1.Learner over Sessions (proto/oldex/v1/learner.proto).
#pragma once

#include <atomic>
#include <cstddef>

#include "oldex/v1/learner.grpc.pb.h"
#include "server/security/auth.h"
#include "server/services/metrics.h"
#include "server/services/train_stream.h"
#include "server/sessions/sessions.h"

namespace oldex::server {

// ServingState: whether the server has finished loading (RPCs before that are UNAVAILABLE).
struct ServingState {
  std::atomic<bool> ready{false};
  std::atomic<bool> stopping{false};
};

// Classify and StreamTrain are callback methods (Classify runs on gRPC's callback threads,
// never on a thread that trains: thread_priority.h; StreamTrain's reactions only move messages
// and train on a TrainingPool: train_stream.h); the other methods are synchronous.  Every call is
// authorised (auth.h): CreateSession needs an admin token, training write access to the session (a
// robot token trains only its own robot's sequences), Classify read access.
class LearnerService final : public v1::Learner::WithCallbackMethod_StreamTrain<
                                 v1::Learner::WithCallbackMethod_Classify<v1::Learner::Service>> {
 public:
  // `pool` trains for StreamTrain (and RobotLink: robot_link_service.h).
  LearnerService(Sessions& sessions, Store& store, Auth& auth, const ServingState& state,
                 Metrics& metrics, RefusalLog& refusals, TrainingPool& pool)
      : sessions_(sessions),
        store_(store),
        auth_(auth),
        state_(state),
        metrics_(metrics),
        streams_(sessions, store, metrics, refusals, pool) {}

  // StopStreams ends every training stream with UNAVAILABLE (the server is stopping).
  void StopStreams() { streams_.StopAll(); }

  grpc::Status CreateSession(grpc::ServerContext*, const v1::CreateSessionRequest* request,
                             v1::Session* response) override;
  grpc::Status Train(grpc::ServerContext*, const v1::TrainRequest* request,
                     v1::TrainResponse* response) override;
  grpc::ServerBidiReactor<v1::TrainRequest, v1::TrainResponse>* StreamTrain(
      grpc::CallbackServerContext* context) override;
  grpc::ServerUnaryReactor* Classify(grpc::CallbackServerContext* context,
                                     const v1::ClassifyRequest* request,
                                     v1::ClassifyResponse* response) override;

 private:
  grpc::Status ClassifyImpl(const v1::ClassifyRequest& request, v1::ClassifyResponse* response);
  Sessions& sessions_;
  Store& store_;
  Auth& auth_;
  const ServingState& state_;
  Metrics& metrics_;
  TrainStreams streams_;
};

// SessionMessage describes a session for the API.
v1::Session SessionMessage(const Session& s);

}  // namespace oldex::server
