// robots.h — the robots connected now (RobotLink.Connect), and how the rest of the server talks
// to them: send a command, wait for its CommandDone.
//
// A robot id has at most one live connection: a robot that dials again (its old link died
// without the server noticing) replaces the old one, which is cancelled.  Commands waiting on
// a replaced or closed connection fail with UNAVAILABLE, so the caller (the chain) can wait for
// the robot to come back and send again.
//
// Thread safety: all methods may be called from any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "oldex/v1/admin.pb.h"
#include "oldex/v1/robot_link.pb.h"
#include "server/sessions/session.h"

namespace oldex::server {

// RobotChannel: how a connection reaches its robot — the RobotLink stream in the server
// (server/services/robot_link_service.cc), a robot in the same process in the unit tests.
class RobotChannel {
 public:
  virtual ~RobotChannel() = default;
  // Write sends one command; false once the robot cannot be reached.
  virtual bool Write(const v1::ServerCommand& command) = 0;
  // Cancel ends the link (a replaced connection, the server stopping).
  virtual void Cancel() = 0;
};

class RobotConnection {
 public:
  // `channel` must stay valid until Close() has returned; after that the connection never
  // uses it (the link's handler closes the connection, through RobotRegistry::Remove, before
  // its channel goes).
  RobotConnection(v1::RobotHello hello, std::string peer, RobotChannel& channel);

  const v1::RobotHello& hello() const { return hello_; }

  // Send writes one message (serialised with every other writer).  UNAVAILABLE once closed.
  absl::Status Send(const v1::ServerCommand& command);

  // Command sends `command` with a fresh command id and waits for its CommandDone: DEADLINE_
  // EXCEEDED after `timeout`, UNAVAILABLE if the connection closes first, ABORTED with the
  // robot's message if it reports an error, CANCELLED soon after `*cancel` turns true.
  absl::StatusOr<v1::CommandDone> Command(v1::ServerCommand command,
                                          std::chrono::milliseconds timeout,
                                          const std::atomic<bool>* cancel = nullptr);

  // The link's reader hands over what the robot sent.
  void Done(const v1::CommandDone& done);
  void Observed(const v1::JointSequence& sequence);  // trained and acknowledged
  void Answered();  // an observation was answered (acknowledged or refused)
  // WaitResent: true once as many observations were answered as the hello said the robot
  // held unacknowledged (its re-sends are in), false after `timeout` or when closed.
  bool WaitResent(std::chrono::milliseconds timeout);
  void SetStatus(const v1::RobotStatus& status);

  // The observation acknowledged under `sequence_id` on this connection, if still held (the
  // last few are kept for the chain, which turns them into the student's motion plan).
  std::optional<v1::JointSequence> Observation(std::uint64_t sequence_id) const;

  // Close wakes every waiter; with `cancel` it also cancels the link (a replaced connection,
  // the server stopping).  Once it returns the channel is not used again.
  void Close(bool cancel);
  bool closed() const;
  v1::Robot Describe() const;

 private:
  static constexpr std::size_t kKeptObservations = 64;
  const v1::RobotHello hello_;
  const std::string peer_;
  const std::int64_t connected_unix_ms_;
  RobotChannel& channel_;

  std::mutex write_mu_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool closed_ = false;
  std::uint64_t next_command_ = 1;
  std::map<std::uint64_t, std::optional<v1::CommandDone>> waiting_;
  std::map<std::uint64_t, v1::JointSequence> observations_;
  std::uint64_t observed_ = 0, answered_ = 0;
  std::int64_t last_observation_unix_ms_ = 0;
  v1::RobotStatus status_;
};

// ObservationAnswer: how to answer one observation, and what the session said of it.
struct ObservationAnswer {
  v1::Ack ack;
  // The session's answer when the observation went to it (not for another robot's id).
  std::optional<absl::StatusOr<v1::TrainResponse>> trained;
};

// ObservationAnswers: an answer per observation, in order, up to `error`.
struct ObservationAnswers {
  std::vector<ObservationAnswer> answered;
  // Not OK (the store failing, the session's backlog full): the observation after the answered
  // ones got this error and no answer, and the ones after it were not looked at; the robot keeps
  // them and sends them again after reconnecting.
  absl::Status error;
  // The session's answer to the observation that got `error`.
  std::optional<absl::StatusOr<v1::TrainResponse>> failed;
};

// TrainObservations trains what a robot observed into its session, in order, and says how to
// answer each: an Ack of its sequence id once it is durable (and kept by `robot` for the chain),
// or one with Ack.rejected when it is refused (malformed, wrong joints: INVALID_ARGUMENT, or
// another robot's id; nothing of it is stored).  Any other error (the store failing, the
// session's lease lost) answers nothing from that observation on.  The observations between two
// refusals go to the store in one commit (Session::TrainMany).
ObservationAnswers TrainObservations(Session& session, Store& store, RobotConnection& robot,
                                     std::vector<v1::JointSequence> sequences);

class RobotRegistry {
 public:
  // Add registers a connection, replacing (and closing) an older one of the same robot id.
  void Add(const std::shared_ptr<RobotConnection>& connection);
  // Remove drops `connection` if it is still the robot's current one.
  void Remove(const std::shared_ptr<RobotConnection>& connection);
  std::shared_ptr<RobotConnection> Get(const std::string& robot_id) const;  // null if offline
  // WaitFor returns the robot's connection once it is online, or null after `timeout`.
  std::shared_ptr<RobotConnection> WaitFor(const std::string& robot_id,
                                           std::chrono::milliseconds timeout) const;
  std::vector<v1::Robot> List() const;
  void CloseAll();

 private:
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  std::map<std::string, std::shared_ptr<RobotConnection>> by_id_;
};

}  // namespace oldex::server
