// event_pump.h — one browser's live view of a session: a session's WatchEvents stream turned
// into Server-Sent Events frames, kept up across server restarts.
//
// A thread follows the session: it checks the server is there (GetSession), streams its events
// (following a redirect), and when the stream ends or the server is unreachable says so with a
// `status` frame and tries again every second; once back, a `status` frame with `reconnected`
// and the stream resumes from the last iteration it delivered, without repeating an event.
//
// Frames (docs/web.md): `event: context` (an oldex.v1.SessionEvent holding a context event;
// `id: ITERATION.N`), `event: chain` (one holding a chain's progress), `event: status` (an
// oldex.v1.ConsoleStatus); each `data:` is the message in protobuf's JSON mapping.
//
// Thread safety: Next and Stop may be called from any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "clients/common/connection.h"
#include "oldex/v1/admin.grpc.pb.h"

namespace oldex::web {

class EventPump {
 public:
  // Frames held for a browser that does not read them; beyond this it is dropped (it
  // reconnects and reloads).
  static constexpr std::size_t kMaxQueued = 20000;

  // Starts following `session` from iteration `from_iteration` (0 = its first), skipping the
  // first `delivered` events of that iteration (the browser has them), on `channel`
  // (redirects opened by `connection`, which must outlive the pump).
  EventPump(const client::ServerConnection& connection, std::shared_ptr<grpc::Channel> channel,
            std::string session, int from_iteration, int delivered);
  ~EventPump();  // Stop()
  EventPump(const EventPump&) = delete;
  EventPump& operator=(const EventPump&) = delete;

  // Next: the next frame, "" when none came within `wait` (time for a keep-alive), nullopt
  // once stopped or dropped for not reading.
  std::optional<std::string> Next(std::chrono::milliseconds wait);
  // Stop cancels the stream and joins the thread.
  void Stop();

 private:
  void Run();
  // Reachable: GetSession answers (its status).
  grpc::Status Reachable();
  // FollowOnce streams until the stream ends; returns its status.
  grpc::Status FollowOnce();
  // Calling registers `context` as the call Stop cancels; false when already stopped.
  bool Calling(grpc::ClientContext* context);
  void Push(std::string frame);
  void PushStatus(bool connected, bool reconnected, const std::string& message);
  // Pause waits `d` or until stopped; false when stopped.
  bool Pause(std::chrono::milliseconds d);

  const client::ServerConnection& connection_;
  const std::shared_ptr<grpc::Channel> channel_;
  const std::unique_ptr<v1::Admin::Stub> admin_;
  const std::string session_;

  // Where the stream resumes: events of `next_iteration_` already delivered are skipped.
  int next_iteration_;
  int delivered_at_next_ = 0;

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> frames_;
  bool stopped_ = false;
  bool dropped_ = false;
  grpc::ClientContext* calling_ = nullptr;  // the call under way, for Stop to cancel
  std::thread thread_;
};

}  // namespace oldex::web
