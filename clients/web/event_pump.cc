#include "clients/web/event_pump.h"

#include <google/protobuf/util/json_util.h>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "clients/web/json.h"
#include "oldex/v1/console.pb.h"

namespace oldex::web {

EventPump::EventPump(const client::ServerConnection& connection,
                     std::shared_ptr<grpc::Channel> channel, std::string session,
                     int from_iteration, int delivered)
    : connection_(connection),
      channel_(std::move(channel)),
      admin_(v1::Admin::NewStub(channel_)),
      session_(std::move(session)),
      next_iteration_(std::max(0, from_iteration)),
      delivered_at_next_(std::max(0, delivered)) {
  Push("retry: 1000\n\n");  // a browser that loses the gateway asks again after a second
  thread_ = std::thread([this] { Run(); });
}

EventPump::~EventPump() { Stop(); }

void EventPump::Stop() {
  {
    std::lock_guard lock(mu_);
    stopped_ = true;
    if (calling_) calling_->TryCancel();
    cv_.notify_all();
  }
  if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
}

std::optional<std::string> EventPump::Next(std::chrono::milliseconds wait) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, wait, [&] { return stopped_ || dropped_ || !frames_.empty(); });
  if (stopped_ || dropped_) return std::nullopt;
  if (frames_.empty()) return "";
  std::string frame = std::move(frames_.front());
  frames_.pop_front();
  return frame;
}

void EventPump::Push(std::string frame) {
  std::lock_guard lock(mu_);
  if (frames_.size() >= kMaxQueued) {
    dropped_ = true;
    if (calling_) calling_->TryCancel();
  } else {
    frames_.push_back(std::move(frame));
  }
  cv_.notify_all();
}

void EventPump::PushStatus(bool connected, bool reconnected, const std::string& message) {
  v1::ConsoleStatus s;
  s.set_server(connection_.Address());
  s.set_connected(connected);
  s.set_reconnected(reconnected);
  s.set_message(message);
  s.set_version(kVersion);
  Push(absl::StrCat("event: status\ndata: ", ToJson(s), "\n\n"));
}

bool EventPump::Pause(std::chrono::milliseconds d) {
  std::unique_lock lock(mu_);
  return !cv_.wait_for(lock, d, [&] { return stopped_ || dropped_; });
}

bool EventPump::Calling(grpc::ClientContext* context) {
  std::lock_guard lock(mu_);
  if (context && (stopped_ || dropped_)) return false;
  calling_ = context;
  return true;
}

grpc::Status EventPump::Reachable() {
  v1::GetSessionRequest get;
  get.set_session(session_);
  v1::Session session;
  const grpc::Status status = net::FollowRedirect<v1::Admin::Stub>(
      connection_.Opener(), *admin_,
      {.session = session_, .deadline = std::chrono::system_clock::now() + std::chrono::seconds(5)},
      [&](v1::Admin::Stub& admin, grpc::ClientContext& context) {
        if (!Calling(&context)) return grpc::Status::CANCELLED;
        const grpc::Status answer = admin.GetSession(&context, get, &session);
        Calling(nullptr);
        return answer;
      });
  return status;
}

grpc::Status EventPump::FollowOnce() {
  v1::WatchEventsRequest request;
  request.set_session(session_);
  request.set_from_iteration(next_iteration_);
  request.set_follow(true);
  int skip = delivered_at_next_;
  return net::FollowRedirect<v1::Admin::Stub>(
      connection_.Opener(), *admin_, {.session = session_},
      [&](v1::Admin::Stub& admin, grpc::ClientContext& context) {
        if (!Calling(&context)) return grpc::Status::CANCELLED;
        auto reader = admin.WatchEvents(&context, request);
        v1::SessionEvent e;
        while (reader->Read(&e)) {
          if (e.has_context()) {
            const int iteration = e.context().iteration();
            if (iteration == next_iteration_ && skip > 0) {
              --skip;  // delivered before the stream was lost
              continue;
            }
            if (iteration != next_iteration_) next_iteration_ = iteration, delivered_at_next_ = 0;
            ++delivered_at_next_;
            Push(absl::StrCat("event: context\nid: ", iteration, ".", delivered_at_next_,
                              "\ndata: ", ToJson(e), "\n\n"));
          } else {
            Push(absl::StrCat("event: chain\ndata: ", ToJson(e), "\n\n"));
          }
        }
        const grpc::Status status = reader->Finish();
        Calling(nullptr);
        return status;
      });
}

void EventPump::Run() {
  bool lost = false;         // the stream was lost at least once
  bool said_down = false;    // the last status frame said "not connected"
  std::string last_message;  // what the last "not connected" frame said
  while (Pause(std::chrono::milliseconds(0))) {
    const grpc::Status reach = Reachable();
    if (!reach.ok()) {
      const std::string message =
          absl::StrCat(CodeName(reach.error_code()), ": ", reach.error_message());
      if (!said_down || message != last_message) PushStatus(false, false, message);
      said_down = true, last_message = message, lost = true;
      if (!Pause(std::chrono::seconds(1))) return;
      continue;
    }
    PushStatus(true, lost, "");
    said_down = false;
    const grpc::Status ended = FollowOnce();
    if (!Pause(std::chrono::milliseconds(0))) return;
    lost = true;
    last_message = absl::StrCat("the event stream ended (", CodeName(ended.error_code()),
                                ended.error_message().empty() ? "" : ": ", ended.error_message(),
                                "); the server stopped or restarted");
    spdlog::info("watch {}: {}", session_, last_message);
    PushStatus(false, false, last_message);
    said_down = true;
    if (!Pause(std::chrono::seconds(1))) return;
  }
}

}  // namespace oldex::web
