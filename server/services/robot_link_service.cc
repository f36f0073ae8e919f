#include "server/services/robot_link_service.h"

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/util/version.h"
#include "server/services/grpc_status.h"
#include "server/sessions/thread_priority.h"

namespace oldex::server {
namespace {

const std::string kServerVersion = std::string("oldex-server ") + util::kVersion;

// StreamChannel: a connection's commands go down its RobotLink stream.
class StreamChannel final : public RobotChannel {
 public:
  StreamChannel(grpc::ServerContext& context, RobotStream& stream)
      : context_(context), stream_(stream) {}
  bool Write(const v1::ServerCommand& command) override { return stream_.Write(command); }
  void Cancel() override { context_.TryCancel(); }

 private:
  grpc::ServerContext& context_;
  RobotStream& stream_;
};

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
  StreamChannel channel(*context, *stream);
  auto robot = std::make_shared<RobotConnection>(first.hello(), context->peer(), channel);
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
  std::optional<absl::StatusOr<v1::TrainResponse>> trained;
  absl::StatusOr<v1::Ack> ack =
      TrainObservation(session, store_, robot, std::move(sequence), &trained);
  if (trained) {
    metrics_.CountObservation(static_cast<int>(trained->status().code()));
    if (trained->ok()) metrics_.AddSequences((*trained)->accepted(), (*trained)->duplicates());
  }
  if (!ack.ok()) return ack.status();
  v1::ServerCommand answer;
  *answer.mutable_ack() = *std::move(ack);
  return robot.Send(answer);
}

}  // namespace oldex::server
