#include "server/chain/robots.h"

#include <algorithm>

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "common/util/clock.h"

namespace oldex::server {

using util::NowUnixMs;

RobotConnection::RobotConnection(v1::RobotHello hello, std::string peer, RobotChannel& channel)
    : hello_(std::move(hello)),
      peer_(std::move(peer)),
      connected_unix_ms_(NowUnixMs()),
      channel_(channel) {
  for (const std::string& j : hello_.joint_names()) status_.add_joint_names(j);
}

absl::Status RobotConnection::Send(const v1::ServerCommand& command) {
  std::lock_guard write(write_mu_);
  if (closed() || !channel_.Write(command)) {
    return absl::UnavailableError(absl::StrCat("robot ", hello_.robot_id(), " is offline"));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::CommandDone> RobotConnection::Command(v1::ServerCommand command,
                                                         std::chrono::milliseconds timeout,
                                                         const std::atomic<bool>* cancel) {
  std::uint64_t id = 0;
  {
    std::lock_guard lock(mu_);
    id = next_command_++;
    waiting_[id];
  }
  command.set_command_id(id);
  if (absl::Status s = Send(command); !s.ok()) {
    std::lock_guard lock(mu_);
    waiting_.erase(id);
    return s;
  }
  std::unique_lock lock(mu_);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  auto over = [&] { return closed_ || waiting_[id].has_value(); };
  bool answered = false, cancelled = false;
  // In slices, so that a cancel (the chain stopping) is seen within one.
  while (!(answered = over()) && !(cancelled = cancel && *cancel) &&
         std::chrono::steady_clock::now() < deadline) {
    cv_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() +
                                                std::chrono::milliseconds(100)));
  }
  std::optional<v1::CommandDone> done = std::move(waiting_[id]);
  waiting_.erase(id);
  if (!done && cancelled) return absl::CancelledError("stopped");
  if (done) {
    if (!done->error().empty()) {
      return absl::AbortedError(absl::StrCat("robot ", hello_.robot_id(), ": ", done->error()));
    }
    return *std::move(done);
  }
  if (!answered) {
    return absl::DeadlineExceededError(absl::StrCat("robot ", hello_.robot_id(),
                                                    " did not answer command ", id, " within ",
                                                    timeout.count(), " ms"));
  }
  return absl::UnavailableError(absl::StrCat("robot ", hello_.robot_id(), " went offline"));
}

void RobotConnection::Done(const v1::CommandDone& done) {
  std::lock_guard lock(mu_);
  auto it = waiting_.find(done.command_id());
  if (it == waiting_.end()) return;  // answered too late, or not ours
  it->second = done;
  cv_.notify_all();
}

void RobotConnection::Observed(const v1::JointSequence& sequence) {
  std::lock_guard lock(mu_);
  ++observed_;
  last_observation_unix_ms_ = NowUnixMs();
  observations_[sequence.sequence_id()] = sequence;
  while (observations_.size() > kKeptObservations) observations_.erase(observations_.begin());
}

void RobotConnection::Answered() {
  std::lock_guard lock(mu_);
  ++answered_;
  cv_.notify_all();
}

bool RobotConnection::WaitResent(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  return cv_.wait_for(lock, timeout, [&] {
    return closed_ || answered_ >= hello_.unacknowledged();
  }) && !closed_;
}

void RobotConnection::SetStatus(const v1::RobotStatus& status) {
  std::lock_guard lock(mu_);
  status_ = status;
}

std::optional<v1::JointSequence> RobotConnection::Observation(std::uint64_t sequence_id) const {
  std::lock_guard lock(mu_);
  auto it = observations_.find(sequence_id);
  if (it == observations_.end()) return std::nullopt;
  return it->second;
}

void RobotConnection::Close(bool cancel) {
  {
    std::lock_guard lock(mu_);
    // Under mu_: once a connection is closed its channel is never cancelled, so a handler that
    // closed it (Remove) may return and take the channel with it.
    if (cancel && !closed_) channel_.Cancel();
    closed_ = true;
    cv_.notify_all();
  }
  std::lock_guard write(write_mu_);  // a Write in flight has returned: the channel is unused now
}

bool RobotConnection::closed() const {
  std::lock_guard lock(mu_);
  return closed_;
}

v1::Robot RobotConnection::Describe() const {
  std::lock_guard lock(mu_);
  v1::Robot r;
  r.set_robot_id(hello_.robot_id());
  r.set_session(hello_.session());
  *r.mutable_joint_names() = status_.joint_names();
  r.set_virtual_body(hello_.virtual_body());
  r.set_state(status_.state());
  r.set_connected_unix_ms(connected_unix_ms_);
  r.set_observations(observed_);
  r.set_peer(peer_);
  r.set_software_version(hello_.software_version());
  for (const std::string& j : hello_.joint_names()) {
    if (std::find(status_.joint_names().begin(), status_.joint_names().end(), j) ==
        status_.joint_names().end()) {
      r.add_lost_joints(j);
    }
  }
  r.set_last_observation_unix_ms(last_observation_unix_ms_);
  return r;
}

namespace {

// Refusal: whether the session's error refuses the observation for good (the robot is told
// why) rather than failing the link.  Only a malformed observation is: FAILED_PRECONDITION, for
// an observation (which ends no iteration), means the session is not this server's to train
// (served elsewhere, or its lease lost), and the robot must send it again where it is.
bool Refusal(const absl::Status& s) { return s.code() == absl::StatusCode::kInvalidArgument; }

}  // namespace

ObservationAnswers TrainObservations(Session& session, Store& store, RobotConnection& robot,
                                     std::vector<v1::JointSequence> sequences) {
  const std::string& robot_id = robot.hello().robot_id();
  ObservationAnswers out;
  for (std::size_t i = 0; i < sequences.size();) {
    // The run of this robot's observations from i, one request each, for one commit.
    std::vector<v1::TrainRequest> requests;
    for (std::size_t j = i; j < sequences.size(); ++j) {
      v1::JointSequence& s = sequences[j];
      if (s.robot_id().empty()) s.set_robot_id(robot_id);
      if (s.robot_id() != robot_id) break;
      v1::TrainRequest& r = requests.emplace_back();
      r.set_session(session.name());
      *r.add_sequences() = s;
    }
    if (requests.empty()) {  // another robot's id: refused here, not shown to the session
      ObservationAnswer& a = out.answered.emplace_back();
      a.ack.set_sequence_id(sequences[i].sequence_id());
      a.ack.set_rejected(absl::StrCat("observation robot_id '", sequences[i].robot_id(),
                                      "' is not this connection's robot '", robot_id, "'"));
      ++i;
      continue;
    }
    std::vector<const v1::TrainRequest*> group;
    for (const v1::TrainRequest& r : requests) group.push_back(&r);
    for (absl::StatusOr<v1::TrainResponse>& response : session.TrainMany(group, store)) {
      const v1::JointSequence& s = sequences[i++];
      if (!response.ok() && !Refusal(response.status())) {
        spdlog::error("robot {}: observation {} not stored: {}", robot_id, s.sequence_id(),
                      response.status().ToString());
        out.error = response.status();
        out.failed = std::move(response);
        return out;
      }
      ObservationAnswer& a = out.answered.emplace_back();
      a.ack.set_sequence_id(s.sequence_id());
      if (response.ok()) {
        robot.Observed(s);
      } else {
        spdlog::warn("robot {}: observation {} refused: {}", robot_id, s.sequence_id(),
                     std::string(response.status().message()));
        a.ack.set_rejected(std::string(response.status().message()));
      }
      a.trained = std::move(response);
    }
  }
  return out;
}

void RobotRegistry::Add(const std::shared_ptr<RobotConnection>& connection) {
  std::shared_ptr<RobotConnection> old;
  {
    std::lock_guard lock(mu_);
    auto& slot = by_id_[connection->hello().robot_id()];
    old = std::move(slot);
    slot = connection;
    cv_.notify_all();
  }
  if (old) old->Close(true);
}

void RobotRegistry::Remove(const std::shared_ptr<RobotConnection>& connection) {
  connection->Close(false);
  std::lock_guard lock(mu_);
  auto it = by_id_.find(connection->hello().robot_id());
  if (it != by_id_.end() && it->second == connection) by_id_.erase(it);
}

std::shared_ptr<RobotConnection> RobotRegistry::Get(const std::string& robot_id) const {
  std::lock_guard lock(mu_);
  auto it = by_id_.find(robot_id);
  return it == by_id_.end() ? nullptr : it->second;
}

std::shared_ptr<RobotConnection> RobotRegistry::WaitFor(const std::string& robot_id,
                                                        std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, timeout, [&] { return by_id_.count(robot_id) > 0; });
  auto it = by_id_.find(robot_id);
  return it == by_id_.end() ? nullptr : it->second;
}

std::vector<v1::Robot> RobotRegistry::List() const {
  std::lock_guard lock(mu_);
  std::vector<v1::Robot> out;
  for (const auto& [id, c] : by_id_) out.push_back(c->Describe());
  return out;
}

void RobotRegistry::CloseAll() {
  std::map<std::string, std::shared_ptr<RobotConnection>> all;
  {
    std::lock_guard lock(mu_);
    all.swap(by_id_);
    cv_.notify_all();
  }
  for (auto& [id, c] : all) c->Close(true);
}

}  // namespace oldex::server
