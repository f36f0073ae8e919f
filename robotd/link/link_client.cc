#include "robotd/link/link_client.h"

#include <spdlog/spdlog.h>

#include <random>

#include "absl/strings/str_cat.h"
#include "common/net/call.h"

namespace oldex::robotd {
namespace {

using net::CodeName;

// IsRefusal: a hello answered with this code will be answered so again (a wrong session,
// robot id, token or role); anything else (the server down, busy, draining, moving the session)
// may pass.
bool IsRefusal(grpc::StatusCode code) {
  return code == grpc::StatusCode::INVALID_ARGUMENT || code == grpc::StatusCode::NOT_FOUND ||
         code == grpc::StatusCode::PERMISSION_DENIED || code == grpc::StatusCode::UNAUTHENTICATED;
}

}  // namespace

LinkClient::LinkClient(LinkOptions options, CommandHandler handler)
    : options_(std::move(options)), handler_(std::move(handler)) {
  Dial(options_.server);
}

void LinkClient::Dial(const std::string& address) {
  target_ = address;
  auto channel = net::OpenChannel(address, options_.security);
  if (!channel.ok()) {
    spdlog::error("link to {}: {}", address, std::string(channel.status().message()));
    stub_.reset();
    return;
  }
  stub_ = v1::RobotLink::NewStub(*channel);
}

LinkClient::~LinkClient() { Stop(); }

void LinkClient::Start() {
  std::lock_guard lock(mu_);
  if (loop_.joinable()) return;
  loop_ = std::thread([this] { Loop(); });
  worker_ = std::thread([this] { Worker(); });
}

void LinkClient::Stop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
    if (context_) context_->TryCancel();
    cv_.notify_all();
  }
  if (loop_.joinable()) loop_.join();
  if (worker_.joinable()) worker_.join();
}

absl::StatusOr<std::uint64_t> LinkClient::Send(v1::JointSequence observation) {
  std::lock_guard lock(mu_);
  if (buffer_.size() >= options_.buffer_limit) {
    return absl::ResourceExhaustedError(
        absl::StrCat(buffer_.size(),
                     " observations are waiting for the server's "
                     "acknowledgement (the buffer's limit); this one is refused"));
  }
  Entry& e = buffer_.emplace_back();
  e.ticket = next_ticket_++;
  e.sequence = std::move(observation);
  e.sequence.set_robot_id(options_.hello.robot_id());
  cv_.notify_all();
  return e.ticket;
}

absl::StatusOr<std::uint64_t> LinkClient::WaitAcked(std::uint64_t ticket,
                                                    std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  if (!cv_.wait_for(lock, timeout, [&] { return stop_ || outcomes_.count(ticket) > 0; }) ||
      !outcomes_.count(ticket)) {
    return absl::DeadlineExceededError(
        absl::StrCat("observation ", ticket, " not acknowledged within ", timeout.count(), " ms"));
  }
  const Outcome o = outcomes_[ticket];
  outcomes_.erase(ticket);
  if (!o.rejected.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("the server refused it: ", o.rejected));
  }
  return o.id;
}

void LinkClient::SetStatus(const v1::RobotStatus& status) {
  std::lock_guard lock(mu_);
  status_ = status;
  status_pending_ = true;
  cv_.notify_all();
}

bool LinkClient::WaitConnected(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  return cv_.wait_for(lock, timeout, [&] { return connected_; });
}

absl::Status LinkClient::refusal() const {
  std::lock_guard lock(mu_);
  return refusal_;
}

LinkStats LinkClient::stats() const {
  std::lock_guard lock(mu_);
  LinkStats s = stats_;
  s.connected = connected_;
  s.unacked = buffer_.size();
  return s;
}

void LinkClient::Loop() {
  std::mt19937_64 rng(std::random_device{}());
  std::uniform_real_distribution<double> jitter(0.5, 1.0);
  auto backoff = options_.initial_backoff;
  for (;;) {
    grpc::ClientContext context;
    {
      std::lock_guard lock(mu_);
      if (stop_) return;
      context_ = &context;
    }
    const bool welcomed = Connection(context);
    std::unique_lock lock(mu_);
    context_ = nullptr;
    if (stop_) return;
    // A link that was up starts backing off afresh; one that never came up backs off further.
    backoff = welcomed ? options_.initial_backoff : std::min(backoff * 2, options_.max_backoff);
    const auto wait = std::chrono::milliseconds(
        static_cast<std::int64_t>(static_cast<double>(backoff.count()) * jitter(rng)));
    cv_.wait_for(lock, wait, [&] { return stop_; });
  }
}

bool LinkClient::Connection(grpc::ClientContext& context) {
  // For proxies that route by session (deploy/envoy).
  context.AddMetadata(net::kSessionMetadata, options_.hello.session());
  if (!stub_) {
    Dial(options_.server);  // the files may be fixed by now
    if (!stub_) return false;
  }
  auto stream = stub_->Connect(&context);
  v1::RobotMessage hello;
  *hello.mutable_hello() = options_.hello;
  {
    std::lock_guard lock(mu_);
    hello.mutable_hello()->set_unacknowledged(static_cast<std::uint32_t>(buffer_.size()));
  }
  v1::ServerCommand first;
  const bool answered = stream->Write(hello) && stream->Read(&first);
  if (!answered || !first.has_welcome()) {
    // A server that spoke out of turn would keep the call open; one that ended it has sent
    // its status (and a redirect's metadata), which a cancel would lose.
    if (answered) context.TryCancel();
    const grpc::Status s = stream->Finish();
    if (const std::optional<std::string> owner = net::RedirectIn(context, s)) {
      // Another server on the same store serves the session: go there.
      const std::string address = *owner;
      spdlog::info("link to {}: the session is served by {}; connecting there", target_, address);
      Dial(address);
      return false;
    }
    if (IsRefusal(s.error_code())) {
      // The server understood the hello and said no: give it refusal_patience to change its
      // answer (a session or token being set up), then stop.
      const auto now = std::chrono::steady_clock::now();
      if (!refused_since_) {
        refused_since_ = now;
        spdlog::warn("link to {}: refused ({}: {}); trying again for {} s", target_,
                     CodeName(s.error_code()), s.error_message(),
                     std::chrono::duration<double>(options_.refusal_patience).count());
      }
      if (now - *refused_since_ >= options_.refusal_patience) {
        std::lock_guard lock(mu_);
        refusal_ = absl::Status(static_cast<absl::StatusCode>(s.error_code()),
                                absl::StrCat("the server at ", target_, " refused this robot (",
                                             CodeName(s.error_code()), "): ", s.error_message()));
        stop_ = true;
        cv_.notify_all();
      }
      return false;
    }
    refused_since_.reset();
    spdlog::warn("link to {}: not connected ({}: {}); retrying", target_, CodeName(s.error_code()),
                 net::ExplainFailure(target_, options_.security, s));
    // A server we were sent to that fails: back to the configured one, which takes the session
    // over once its server's lease expires, or names its new server.
    if (target_ != options_.server) Dial(options_.server);
    return false;
  }
  refused_since_.reset();
  std::uint64_t generation = 0;
  {
    std::lock_guard lock(mu_);
    next_id_ = std::max(next_id_, first.welcome().last_sequence_id() + 1);
    connected_ = true;
    generation = ++generation_;
    sent_upto_ = 0;  // everything unacknowledged goes again
    status_pending_ = status_.has_value();
    ++stats_.connects;
    cv_.notify_all();
  }
  spdlog::info("link to {}: connected ({}), {} observations to (re-)send", target_,
               first.welcome().server_version(), stats().unacked);
  std::thread writer([&] { Writer(*stream, generation); });
  v1::ServerCommand c;
  while (stream->Read(&c)) {
    std::lock_guard lock(mu_);
    if (c.has_ack()) {
      const std::uint64_t id = c.ack().sequence_id();
      for (std::size_t i = 0; i < buffer_.size(); ++i) {
        if (buffer_[i].id != id) continue;
        outcomes_[buffer_[i].ticket] = {id, c.ack().rejected()};
        buffer_.erase(buffer_.begin() + static_cast<std::ptrdiff_t>(i));
        if (i < sent_upto_) --sent_upto_;
        ++(c.ack().rejected().empty() ? stats_.acked : stats_.rejected);
        if (!c.ack().rejected().empty()) {
          spdlog::warn("observation {} refused by the server: {}", id, c.ack().rejected());
        }
        break;
      }
    } else if (c.has_perform() || c.has_observe() || c.has_damage()) {
      commands_.emplace_back(generation, c);
    }
    cv_.notify_all();
  }
  {
    std::lock_guard lock(mu_);
    connected_ = false;
    cv_.notify_all();
  }
  writer.join();
  const grpc::Status s = stream->Finish();
  spdlog::warn("link to {}: disconnected ({}: {})", target_, CodeName(s.error_code()),
               s.error_message());
  if (target_ != options_.server) Dial(options_.server);
  return true;
}

void LinkClient::Writer(grpc::ClientReaderWriter<v1::RobotMessage, v1::ServerCommand>& stream,
                        std::uint64_t generation) {
  std::unique_lock lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] {
      return stop_ || !connected_ || generation_ != generation || status_pending_ ||
             !dones_.empty() || sent_upto_ < buffer_.size();
    });
    if (stop_ || !connected_ || generation_ != generation) return;
    v1::RobotMessage m;
    if (!dones_.empty()) {
      auto [g, done] = std::move(dones_.front());
      dones_.pop_front();
      if (g != generation) continue;  // for a connection that is gone
      *m.mutable_done() = std::move(done);
    } else if (status_pending_) {
      status_pending_ = false;
      *m.mutable_status() = *status_;
    } else {
      Entry& e = buffer_[sent_upto_++];
      if (e.id == 0) {
        e.id = next_id_++;
        e.sequence.set_sequence_id(e.id);
      }
      *m.mutable_observation() = e.sequence;
      ++stats_.sent;
    }
    lock.unlock();
    const bool ok = stream.Write(m);
    lock.lock();
    if (!ok) return;  // the reader sees the end too
  }
}

void LinkClient::Worker() {
  for (;;) {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return stop_ || !commands_.empty(); });
    if (stop_) return;
    auto [generation, command] = std::move(commands_.front());
    commands_.pop_front();
    if (generation != generation_) continue;  // its connection died; the server re-sends it
    lock.unlock();
    v1::CommandDone done = handler_(command);
    done.set_command_id(command.command_id());
    lock.lock();
    if (generation == generation_ && connected_) {
      dones_.emplace_back(generation, std::move(done));
      cv_.notify_all();
    }
  }
}

}  // namespace oldex::robotd
