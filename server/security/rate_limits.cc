#include "server/security/rate_limits.h"

#include <algorithm>
#include <thread>

#include "absl/strings/str_cat.h"

namespace oldex::server {
namespace {

constexpr auto kIdle = std::chrono::minutes(1);

}  // namespace

RateLimits::Clock::duration RateLimits::Refill(Bucket& b, double rate, Clock::time_point now) {
  if (b.fresh) {
    b.fresh = false;
    b.tokens = rate;
  } else {
    b.tokens = std::min(rate, b.tokens + rate * std::chrono::duration<double>(now - b.at).count());
  }
  b.at = now;
  if (b.tokens >= 0) return Clock::duration::zero();
  return std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(-b.tokens / rate));
}

RateLimits::Clock::duration RateLimits::Wait(const std::string& peer, const std::string& session,
                                             Clock::time_point now) {
  Clock::duration wait = Clock::duration::zero();
  if (connection_rps_ > 0) wait = std::max(wait, Refill(connections_[peer], connection_rps_, now));
  if (session_sps_ > 0 && !session.empty()) {
    wait = std::max(wait, Refill(sessions_[session], session_sps_, now));
  }
  return wait;
}

void RateLimits::Take(const std::string& peer, const std::string& session, std::size_t sequences) {
  if (connection_rps_ > 0) connections_[peer].tokens -= 1;
  if (session_sps_ > 0 && !session.empty()) {
    sessions_[session].tokens -= static_cast<double>(sequences);
  }
}

void RateLimits::Prune(Clock::time_point now) {
  if (now - pruned_ < kIdle) return;
  pruned_ = now;
  for (auto* m : {&connections_, &sessions_}) {
    for (auto it = m->begin(); it != m->end();) {
      it = now - it->second.at > kIdle ? m->erase(it) : std::next(it);
    }
  }
}

absl::Status RateLimits::Admit(const std::string& peer, const std::string& session,
                               std::size_t sequences) {
  if (connection_rps_ <= 0 && session_sps_ <= 0) return absl::OkStatus();
  std::lock_guard lock(mu_);
  const auto now = now_();
  Prune(now);
  const auto wait = Wait(peer, session, now);
  if (wait > Clock::duration::zero()) {
    const bool connection = connection_rps_ > 0 && connections_[peer].tokens < 0;
    return absl::ResourceExhaustedError(absl::StrCat(
        connection
            ? absl::StrCat("this connection is over its ", connection_rps_, " requests/s")
            : absl::StrCat("session '", session, "' is over its ", session_sps_, " sequences/s"),
        "; retry in ", std::chrono::duration_cast<std::chrono::milliseconds>(wait).count() + 1,
        " ms"));
  }
  Take(peer, session, sequences);
  return absl::OkStatus();
}

void RateLimits::Pace(const std::string& peer, const std::string& session, std::size_t sequences) {
  for (;;) {
    const auto wait = TryTake(peer, session, sequences);
    if (wait <= Clock::duration::zero()) return;
    std::this_thread::sleep_for(wait);
  }
}

RateLimits::Clock::duration RateLimits::TryTake(const std::string& peer, const std::string& session,
                                                std::size_t sequences) {
  if (connection_rps_ <= 0 && session_sps_ <= 0) return Clock::duration::zero();
  std::lock_guard lock(mu_);
  const auto now = now_();
  Prune(now);
  const auto wait = Wait(peer, session, now);
  if (wait > Clock::duration::zero()) return wait;
  Take(peer, session, sequences);
  return Clock::duration::zero();
}

}  // namespace oldex::server
