// learner_service.h — oldex.v1.Learner over Sessions (proto/oldex/v1/learner.proto).
#pragma once

#include <atomic>
#include <chrono>

#include "oldex/v1/learner.grpc.pb.h"
#include "server/auth.h"
#include "server/metrics.h"
#include "server/sessions.h"

namespace oldex::server {

// ServingState: whether the server has finished loading (RPCs before that are UNAVAILABLE).
struct ServingState {
  std::atomic<bool> ready{false};
  std::atomic<bool> stopping{false};
};

// Classify is a callback method (it runs on gRPC's callback threads, never on a thread that
// trains: thread_priority.h); the other methods are synchronous.  Every call is authorised
// (auth.h): CreateSession needs an admin token, training write access to the session (a robot
// token trains only its own robot's sequences), Classify read access.
class LearnerService final : public v1::Learner::WithCallbackMethod_Classify<v1::Learner::Service> {
 public:
  LearnerService(Sessions& sessions, Store& store, Auth& auth, const ServingState& state,
                 Metrics& metrics)
      : sessions_(sessions), store_(store), auth_(auth), state_(state), metrics_(metrics) {}

  grpc::Status CreateSession(grpc::ServerContext*, const v1::CreateSessionRequest* request,
                             v1::Session* response) override;
  grpc::Status Train(grpc::ServerContext*, const v1::TrainRequest* request,
                     v1::TrainResponse* response) override;
  grpc::Status StreamTrain(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::TrainResponse, v1::TrainRequest>* stream) override;
  grpc::ServerUnaryReactor* Classify(grpc::CallbackServerContext* context,
                                     const v1::ClassifyRequest* request,
                                     v1::ClassifyResponse* response) override;

 private:
  static constexpr std::size_t kMaxPipelined = 256;        // requests taken from a stream at once
  static constexpr std::size_t kMaxQueued = 1024;          // read from a stream, not yet trained
  static constexpr std::chrono::seconds kRefusalGrace{2};  // StreamTrainImpl
  grpc::Status ClassifyImpl(const v1::ClassifyRequest& request, v1::ClassifyResponse* response);
  grpc::Status StreamTrainImpl(
      const Principal& caller, grpc::ServerContext* context,
      grpc::ServerReaderWriter<v1::TrainResponse, v1::TrainRequest>* stream);
  Sessions& sessions_;
  Store& store_;
  Auth& auth_;
  const ServingState& state_;
  Metrics& metrics_;
};

// SessionMessage describes a session for the API.
v1::Session SessionMessage(const Session& s);

}  // namespace oldex::server
