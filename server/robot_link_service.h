// robot_link_service.h — oldex.v1.RobotLink, the stream robotd opens to the server.
//
// Not served yet: the robot daemon and the imitation game arrive with issue 5/6.  Connect
// answers UNIMPLEMENTED with that reason, so the service is visible (reflection, health) and a
// robot that dials in gets a clear answer rather than a hang.
#pragma once

#include "oldex/v1/robot_link.grpc.pb.h"

namespace oldex::server {

class RobotLinkService final : public v1::RobotLink::Service {
 public:
  grpc::Status Connect(grpc::ServerContext*,
                       grpc::ServerReaderWriter<v1::ServerCommand, v1::RobotMessage>*) override {
    return grpc::Status(grpc::StatusCode::UNIMPLEMENTED,
                        "RobotLink.Connect is not served by this server version yet (robotd and "
                        "the imitation game come with a later release)");
  }
};

}  // namespace oldex::server
