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
#pragma once

#include "oldex/v1/robot_link.grpc.pb.h"
#include "server/chain/robots.h"
#include "server/security/auth.h"
#include "server/services/learner_service.h"

namespace oldex::server {

using RobotStream = grpc::ServerReaderWriter<v1::ServerCommand, v1::RobotMessage>;

class RobotLinkService final : public v1::RobotLink::Service {
 public:
  RobotLinkService(Sessions& sessions, Store& store, RobotRegistry& robots, Auth& auth,
                   const ServingState& state, Metrics& metrics)
      : sessions_(sessions),
        store_(store),
        robots_(robots),
        auth_(auth),
        state_(state),
        metrics_(metrics) {}

  grpc::Status Connect(grpc::ServerContext* context, RobotStream* stream) override;

 private:
  // Observe trains one observation and answers it; a non-OK status ends the stream.
  absl::Status Observe(Session& session, RobotConnection& robot, v1::JointSequence sequence);

  Sessions& sessions_;
  Store& store_;
  RobotRegistry& robots_;
  Auth& auth_;
  const ServingState& state_;
  Metrics& metrics_;
};

}  // namespace oldex::server
