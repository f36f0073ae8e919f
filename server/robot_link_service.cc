#include "server/robot_link_service.h"

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/util/version.h"
#include "server/grpc_status.h"
#include "server/thread_priority.h"

namespace oldex::server {
namespace {

const std::string kServerVersion = std::string("oldex-server ") + util::kVersion;

absl::Status CheckHello(const v1::RobotHello& hello) {
  if (auto s = ValidateName("robot id", hello.robot_id()); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("hello: ", s.message()));
  }
  if (hello.session().empty()) return absl::InvalidArgumentError("hello: session is empty");
  return absl::OkStatus();
}

}  // namespace

grpc::Status RobotLinkService::Connect(grpc::ServerContext* context, RobotStream* stream) {
  if (!state_.ready) return NotReady();
  LowerForIngest();
  v1::RobotMessage first;
  if (!stream->Read(&first)) return grpc::Status::OK;
  if (!first.has_hello()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "the first message on RobotLink.Connect must be a RobotHello");
  }
  if (auto s = CheckHello(first.hello()); !s.ok()) return ToGrpc(s);
  auto caller = auth_.Identify(*context);
  if (!caller.ok()) return ToGrpc(caller.status());
  for (absl::Status a :
       {Auth::Authorize(*caller, Access::kWrite, first.hello().session(), "RobotLink.Connect"),
        Auth::AuthorizeRobot(*caller, first.hello().robot_id(), "RobotLink.Connect")}) {
    if (!a.ok()) {
      spdlog::warn("robot connection from {} refused: {}", context->peer(),
                   std::string(a.message()));
      return ToGrpc(a);
    }
  }
  auto session = sessions_.Get(first.hello().session());
  if (!session.ok()) return ToGrpc(session.status());

  const std::string robot_id = first.hello().robot_id();
  auto robot = std::make_shared<RobotConnection>(first.hello(), context->peer(), context, stream);
  // The Welcome goes first; only then is the robot registered, so that no command (the chain
  // is waiting for it) can overtake the Welcome on the stream.
  v1::ServerCommand welcome;
  welcome.mutable_welcome()->set_server_version(kServerVersion);
  welcome.mutable_welcome()->set_last_sequence_id((*session)->LastSequenceId(robot_id));
  absl::Status end = robot->Send(welcome);
  if (!end.ok()) return grpc::Status::OK;  // gone already
  robots_.Add(robot);
  spdlog::info("robot {} connected from {} (session {}, joints {}, {} body)", robot_id,
               context->peer(), first.hello().session(),
               absl::StrJoin(first.hello().joint_names(), ","),
               first.hello().virtual_body() ? "virtual" : "real");

  v1::RobotMessage m;
  while (end.ok() && !state_.stopping && stream->Read(&m)) {
    switch (m.message_case()) {
      case v1::RobotMessage::kObservation:
        sessions_.rates().Pace(context->peer(), first.hello().session(), 1);
        end = Observe(**session, *robot, std::move(*m.mutable_observation()));
        robot->Answered();
        break;
      case v1::RobotMessage::kDone:
        robot->Done(m.done());
        break;
      case v1::RobotMessage::kStatus:
        robot->SetStatus(m.status());
        spdlog::info("robot {}: {} (joints {})", robot_id, m.status().state(),
                     absl::StrJoin(m.status().joint_names(), ","));
        break;
      case v1::RobotMessage::kHello:
        end = absl::InvalidArgumentError("a second RobotHello on one connection");
        break;
      case v1::RobotMessage::MESSAGE_NOT_SET:
        end = absl::InvalidArgumentError("an empty RobotMessage");
        break;
    }
  }
  robots_.Remove(robot);
  spdlog::info("robot {} disconnected{}", robot_id,
               end.ok() ? "" : absl::StrCat(": ", end.message()));
  return ToGrpc(end);
}

absl::Status RobotLinkService::Observe(Session& session, RobotConnection& robot,
                                       v1::JointSequence sequence) {
  const std::string& robot_id = robot.hello().robot_id();
  if (sequence.robot_id().empty()) sequence.set_robot_id(robot_id);
  v1::ServerCommand ack;
  ack.mutable_ack()->set_sequence_id(sequence.sequence_id());
  if (sequence.robot_id() != robot_id) {
    ack.mutable_ack()->set_rejected(absl::StrCat("observation robot_id '", sequence.robot_id(),
                                                 "' is not this connection's robot '", robot_id,
                                                 "'"));
    return robot.Send(ack);
  }
  v1::TrainRequest request;
  request.set_session(session.name());
  *request.add_sequences() = sequence;
  auto trained = session.Train(request, store_);
  metrics_.CountObservation(static_cast<int>(trained.status().code()));
  if (trained.ok()) {
    metrics_.AddSequences(trained->accepted(), trained->duplicates());
    robot.Observed(sequence);
    return robot.Send(ack);
  }
  const absl::StatusCode code = trained.status().code();
  if (code == absl::StatusCode::kInvalidArgument || code == absl::StatusCode::kFailedPrecondition) {
    spdlog::warn("robot {}: observation {} refused: {}", robot_id, sequence.sequence_id(),
                 std::string(trained.status().message()));
    ack.mutable_ack()->set_rejected(std::string(trained.status().message()));
    return robot.Send(ack);
  }
  spdlog::error("robot {}: observation {} not stored: {}", robot_id, sequence.sequence_id(),
                trained.status().ToString());
  return trained.status();
}

}  // namespace oldex::server
