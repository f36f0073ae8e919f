// link_client.h — robotd's side of RobotLink.Connect (proto/oldex/v1/robot_link.proto).
//
// It dials the server, says hello, and keeps the stream up: when it breaks, it dials again
// with exponential backoff and jitter (initial_backoff doubling to max_backoff, each wait drawn
// uniformly from [½, 1] of the current step).
//
// Observations (Send) are buffered until the server acknowledges them.  A sequence gets its id
// when first transmitted — the next above the Welcome's last stored id, so a restarted robot
// never re-uses one — and keeps it: after a reconnect every unacknowledged observation is
// re-sent with its id, and the server trains it once.  Policy when the buffer is full
// (`buffer_limit` unacknowledged observations): Send refuses the new observation with
// RESOURCE_EXHAUSTED and keeps everything already buffered (nothing is dropped silently; the
// caller logs it).
//
// Commands (perform, observe, damage) are run one at a time, in order, on a worker thread by
// the handler; its CommandDone goes back on the connection the command came on (a connection
// that died meanwhile drops it: the server sends the command again).
//
// Several servers on one store (docs/server.md, "Several servers"): a server that does not serve
// the session answers the hello with FAILED_PRECONDITION and `oldex-owner: HOST:PORT` in its
// trailing metadata; the link dials that server next, and falls back to the configured one when
// that server fails (the configured one takes the session over once the lease expires).
//
// Security: the channel is opened as `security` says (TLS, mutual TLS, a token).  A TLS failure
// is logged with its reason (net::ExplainFailure) and retried like any other.
//
// A hello the server refuses (INVALID_ARGUMENT, NOT_FOUND, PERMISSION_DENIED, UNAUTHENTICATED: a
// wrong session, robot id, token or role) is tried again for `refusal_patience` (a session
// being created, a token another server made that this one has not loaded yet); refused all
// that time, the link stops and refusal() says why.  Every other failure is retried until Stop.
//
// Thread safety: all public methods may be called from any thread.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "absl/status/statusor.h"
#include "common/net/channel.h"
#include "oldex/v1/robot_link.grpc.pb.h"

namespace oldex::robotd {

struct LinkOptions {
  std::string server = "127.0.0.1:50051";
  net::ClientSecurity security;  // TLS and token (common/net/channel.h)
  v1::RobotHello hello;
  std::size_t buffer_limit = 4096;
  std::chrono::milliseconds initial_backoff{100};
  std::chrono::milliseconds max_backoff{5000};
  std::chrono::milliseconds refusal_patience{10000};
};

struct LinkStats {
  bool connected = false;
  std::uint64_t connects = 0;  // successful hellos
  std::uint64_t sent = 0;      // observation transmissions (re-sends included)
  std::uint64_t acked = 0;
  std::uint64_t rejected = 0;
  std::size_t unacked = 0;
};

class LinkClient {
 public:
  using CommandHandler = std::function<v1::CommandDone(const v1::ServerCommand&)>;

  LinkClient(LinkOptions options, CommandHandler handler);
  ~LinkClient();  // Stop
  LinkClient(const LinkClient&) = delete;
  LinkClient& operator=(const LinkClient&) = delete;

  void Start();
  void Stop();

  // Send buffers an observation for sending; the ticket names it for WaitAcked.
  absl::StatusOr<std::uint64_t> Send(v1::JointSequence observation);
  // WaitAcked: the sequence id the server acknowledged for `ticket`; INVALID_ARGUMENT with the
  // server's reason if it refused it; DEADLINE_EXCEEDED after `timeout`.
  absl::StatusOr<std::uint64_t> WaitAcked(std::uint64_t ticket, std::chrono::milliseconds timeout);
  // SetStatus sends the robot's status now and after every reconnect.
  void SetStatus(const v1::RobotStatus& status);
  // WaitConnected: true once a hello has been welcomed (within `timeout`).
  bool WaitConnected(std::chrono::milliseconds timeout);
  // refusal: OK while the link runs or retries; the server's reason once it refused this robot
  // for good (then the link has stopped).
  absl::Status refusal() const;
  LinkStats stats() const;

 private:
  struct Entry {
    std::uint64_t ticket = 0;
    std::uint64_t id = 0;  // 0 until first transmitted
    v1::JointSequence sequence;
  };
  struct Outcome {
    std::uint64_t id = 0;
    std::string rejected;
  };
  void Loop();  // the connection thread
  // Connection runs one connection's life; true if the server welcomed it.
  bool Connection(grpc::ClientContext& context);
  void Writer(grpc::ClientReaderWriter<v1::RobotMessage, v1::ServerCommand>& stream,
              std::uint64_t generation);
  void Worker();  // runs commands

  const LinkOptions options_;
  const CommandHandler handler_;
  // Dial points the link at `address` (the configured server, or the one a redirect names:
  // `oldex-owner` metadata with FAILED_PRECONDITION); used by the loop thread only.
  void Dial(const std::string& address);
  std::string target_;
  std::unique_ptr<v1::RobotLink::Stub> stub_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  bool connected_ = false;
  absl::Status refusal_;  // set once, with stop_
  // Since when every hello has been refused (loop thread only); empty while none is.
  std::optional<std::chrono::steady_clock::time_point> refused_since_;
  std::uint64_t generation_ = 0;            // connection number
  grpc::ClientContext* context_ = nullptr;  // the live call, for Stop
  std::uint64_t next_ticket_ = 1, next_id_ = 1;
  std::deque<Entry> buffer_;                   // unacknowledged, in order
  std::size_t sent_upto_ = 0;                  // buffer_[0, sent_upto_) sent on this connection
  std::map<std::uint64_t, Outcome> outcomes_;  // ticket -> result, until WaitAcked takes it
  std::map<std::uint64_t, std::uint64_t> ticket_of_id_;
  std::optional<v1::RobotStatus> status_;
  bool status_pending_ = false;
  std::deque<std::pair<std::uint64_t, v1::ServerCommand>> commands_;  // (generation, command)
  std::deque<std::pair<std::uint64_t, v1::CommandDone>> dones_;
  LinkStats stats_;

  std::thread loop_, worker_;
};

}  // namespace oldex::robotd
