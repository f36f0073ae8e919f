#include "server/services/robot_link_service.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/util/version.h"
#include "server/services/grpc_status.h"
#include "server/services/queued_stream.h"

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

// RobotLink: one Connect call (queued_stream.h has its threading), and the channel its
// RobotConnection writes through.  session_ and robot_ are set by the jobs (one at a time, each
// after the last) and read by them, by Take (under the stream's lock, after the job that set
// them) and by Finishing.
class RobotLink final : public QueuedStream<v1::RobotMessage, v1::ServerCommand>,
                        public RobotChannel {
 public:
  RobotLink(RobotLinkService& owner, grpc::CallbackServerContext& context)
      : QueuedStream({context, kRobotLinkMethod, owner.metrics_, owner.refusals_}, owner.pool_,
                     RobotLinkService::kMaxQueued),
        owner_(owner),
        context_(context),
        peer_(context.peer()),
        caller_(owner.state_.ready ? owner.auth_.Identify(context)
                                   : absl::StatusOr<Principal>(NotReadyStatus())) {
    Start(caller_.ok() ? std::nullopt : std::optional(ToGrpc(caller_.status())));
  }

  // RobotChannel: a command (or the Welcome) goes behind the writes due.
  bool Write(const v1::ServerCommand& command) override { return Send(command); }
  void Cancel() override { context_.TryCancel(); }

 private:
  // Wait: observations count against the hello's session's and the connection's rates.
  Clock::duration Wait(const v1::RobotMessage& m) override {
    if (!read_any_) rated_session_ = m.hello().session();  // the job checks that it is a hello
    read_any_ = true;
    if (!m.has_observation()) return Clock::duration::zero();
    return owner_.sessions_.rates().TryTake({peer_, caller_->token_id}, rated_session_, 1);
  }

  // ReadAhead: nothing is read past the hello until it is accepted (so nothing is charged to a
  // session's rate before the caller is known to be allowed it).
  bool ReadAhead() const override { return accepted_; }

  // Take: the observations in a row at the front go together (one commit); anything else, and
  // the hello, alone.
  std::size_t Take(const std::deque<v1::RobotMessage>& queue) override {
    if (!robot_) return 1;
    std::size_t n = 0;
    while (n < queue.size() && queue[n].has_observation()) ++n;
    return n;
  }

  grpc::Status Handle(std::vector<v1::RobotMessage> batch,
                      std::vector<v1::ServerCommand>& answers) override {
    if (owner_.state_.stopping) {
      return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                          "the server is stopping: reconnect and send again what was not "
                          "acknowledged");
    }
    absl::Status handled;
    if (!robot_) {
      handled = Hello(batch.front());
    } else if (batch.front().has_observation()) {
      handled = Observe(batch, answers);
    } else {
      handled = HandleOne(batch.front());
    }
    return ToGrpc(handled);
  }

  void Finishing(const grpc::Status& status) override {
    if (!robot_) return;
    owner_.robots_.Remove(robot_);  // the channel is not used once this returns
    spdlog::info("robot {} disconnected{}", robot_->hello().robot_id(),
                 status.ok() ? "" : absl::StrCat(": ", status.error_message()));
  }

  // Hello checks the first message, answers it with a Welcome and registers the robot.
  absl::Status Hello(const v1::RobotMessage& first) {
    if (!first.has_hello()) {
      return absl::InvalidArgumentError(
          "the first message on RobotLink.Connect must be a RobotHello");
    }
    const v1::RobotHello& hello = first.hello();
    if (auto s = CheckHello(hello); !s.ok()) return s;
    for (absl::Status a :
         {Auth::Authorize(*caller_, Access::kWrite, hello.session(), "RobotLink.Connect"),
          Auth::AuthorizeRobot(*caller_, hello.robot_id(), "RobotLink.Connect")}) {
      if (!a.ok()) return a;
    }
    auto session = owner_.sessions_.Get(hello.session());
    if (!session.ok()) return session.status();
    session_ = *std::move(session);
    auto robot = std::make_shared<RobotConnection>(hello, peer_, *this);
    // The Welcome goes first; only then is the robot registered, so that no command (the chain
    // is waiting for it) can overtake the Welcome on the stream.
    v1::ServerCommand welcome;
    welcome.mutable_welcome()->set_server_version(kServerVersion);
    welcome.mutable_welcome()->set_last_sequence_id(session_->LastSequenceId(hello.robot_id()));
    if (!robot->Send(welcome).ok()) return absl::CancelledError("the robot went away");
    robot_ = robot;
    owner_.robots_.Add(robot_);
    accepted_ = true;
    if (owner_.state_.stopping) {  // registered after Drain closed the robots: end it here
      return absl::UnavailableError("the server is stopping: reconnect");
    }
    spdlog::info("robot {} connected from {} (session {}, joints {}, {} body)", hello.robot_id(),
                 peer_, hello.session(), absl::StrJoin(hello.joint_names(), ","),
                 hello.virtual_body() ? "virtual" : "real");
    return absl::OkStatus();
  }

  // HandleOne: one message after the hello, not an observation.
  absl::Status HandleOne(const v1::RobotMessage& m) {
    switch (m.message_case()) {
      case v1::RobotMessage::kDone:
        robot_->Done(m.done());
        return absl::OkStatus();
      case v1::RobotMessage::kStatus:
        robot_->SetStatus(m.status());
        spdlog::info("robot {}: {} (joints {})", robot_->hello().robot_id(), m.status().state(),
                     absl::StrJoin(m.status().joint_names(), ","));
        return absl::OkStatus();
      case v1::RobotMessage::kHello:
        return absl::InvalidArgumentError("a second RobotHello on one connection");
      case v1::RobotMessage::kObservation:  // Observe's
      case v1::RobotMessage::MESSAGE_NOT_SET:
        break;
    }
    return absl::InvalidArgumentError("an empty RobotMessage");
  }

  // Observe trains observations and answers each; an error (the store's) ends the stream after
  // the answers due before it.
  absl::Status Observe(std::vector<v1::RobotMessage>& batch,
                       std::vector<v1::ServerCommand>& answers) {
    std::vector<v1::JointSequence> sequences;
    for (v1::RobotMessage& m : batch) sequences.push_back(std::move(*m.mutable_observation()));
    ObservationAnswers trained =
        TrainObservations(*session_, owner_.store_, *robot_, std::move(sequences));
    auto count = [&](const std::optional<absl::StatusOr<v1::TrainResponse>>& t) {
      if (!t) return;
      owner_.metrics_.CountObservation(static_cast<int>(t->status().code()));
      if (t->ok()) owner_.metrics_.AddSequences((*t)->accepted(), (*t)->duplicates());
    };
    for (ObservationAnswer& a : trained.answered) {
      count(a.trained);
      *answers.emplace_back().mutable_ack() = std::move(a.ack);
      robot_->Answered();
    }
    if (!trained.error.ok()) {
      count(trained.failed);
      robot_->Answered();
    }
    return trained.error;
  }

  RobotLinkService& owner_;
  grpc::CallbackServerContext& context_;
  const std::string peer_;
  const absl::StatusOr<Principal> caller_;
  std::string rated_session_;  // the first message's session: its rates apply (Wait's)
  bool read_any_ = false;      // Wait's
  std::shared_ptr<Session> session_;
  std::shared_ptr<RobotConnection> robot_;  // registered after the Welcome
  std::atomic<bool> accepted_{false};       // the hello is (robot_ is set)
};

grpc::ServerBidiReactor<v1::RobotMessage, v1::ServerCommand>* RobotLinkService::Connect(
    grpc::CallbackServerContext* context) {
  return new RobotLink(*this, *context);
}

}  // namespace oldex::server
