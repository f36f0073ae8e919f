// robot_link_service.h — oldex.v1.RobotLink: the stream each robot daemon keeps open.
//
// Connect: the first message must be a RobotHello (INVALID_ARGUMENT otherwise, NOT_FOUND for
// an unknown session); the server answers with a Welcome and registers the robot.  Then each
// observation is trained into the hello's session in arrival order and acknowledged once it is
// durable (Ack.sequence_id); one the session refuses (malformed, wrong joints) is acknowledged
// with Ack.rejected and nothing is stored.  A store failure ends the stream with its status, so
// the robot keeps the observation and re-sends it after reconnecting.  CommandDone and
// RobotStatus messages go to the robot's RobotConnection.  With auth required (auth.h) the
// caller needs a token that may write to the hello's session, and a robot token connects only
// as its own robot id.
//
// Threading: StreamTrain's (queued_stream.h).  Each call is a gRPC callback reactor whose
// reactions only move messages; the robot's messages are handled in order by one job at a time
// on the server's TrainingPool (the hello; the observations queued in a row, trained in one
// commit; the robot's answers to commands), and the server's commands and acknowledgements are
// written in order, one write in flight.  Back-pressure: with kMaxQueued messages unanswered, or
// an observation over the connection's or session's rate (rate_limits.h), the stream is not read;
// nothing is read past the hello until it is accepted.  While the server stops, a link ends with
// UNAVAILABLE (or CANCELLED, when Drain closes the robots), and the robot reconnects.
#pragma once

#include "oldex/v1/robot_link.grpc.pb.h"
#include "server/chain/robots.h"
#include "server/security/auth.h"
#include "server/services/learner_service.h"
#include "server/sessions/training_pool.h"

namespace oldex::server {

class RobotLinkService final : public v1::RobotLink::CallbackService {
 public:
  static constexpr std::size_t kMaxQueued = 64;  // messages read, not yet handled

  // Everything given must outlive the service, which must outlive every call (the grpc::Server
  // is shut down first).
  RobotLinkService(Sessions& sessions, Store& store, RobotRegistry& robots, Auth& auth,
                   const ServingState& state, Metrics& metrics, RefusalLog& refusals,
                   TrainingPool& pool)
      : sessions_(sessions),
        store_(store),
        robots_(robots),
        auth_(auth),
        state_(state),
        metrics_(metrics),
        refusals_(refusals),
        pool_(pool) {}

  grpc::ServerBidiReactor<v1::RobotMessage, v1::ServerCommand>* Connect(
      grpc::CallbackServerContext* context) override;

 private:
  friend class RobotLink;

  Sessions& sessions_;
  Store& store_;
  RobotRegistry& robots_;
  Auth& auth_;
  const ServingState& state_;
  Metrics& metrics_;
  RefusalLog& refusals_;
  TrainingPool& pool_;
};

}  // namespace oldex::server
