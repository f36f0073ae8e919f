#include "server/security/rate_limits.h"

#include <algorithm>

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

RateLimits::Clock::duration RateLimits::Wait(const Caller& caller, const std::string& session,
                                             Clock::time_point now) {
  Clock::duration wait = Clock::duration::zero();
  if (rates_.connection_rps > 0) {
    wait = std::max(wait, Refill(connections_[caller.peer], rates_.connection_rps, now));
  }
  if (rates_.token_rps > 0 && !caller.token.empty()) {
    wait = std::max(wait, Refill(tokens_[caller.token], rates_.token_rps, now));
  }
  if (rates_.session_sps > 0 && !session.empty()) {
    wait = std::max(wait, Refill(sessions_[session], rates_.session_sps, now));
  }
  return wait;
}

void RateLimits::Take(const Caller& caller, const std::string& session, std::size_t sequences) {
  if (rates_.connection_rps > 0) connections_[caller.peer].tokens -= 1;
  if (rates_.token_rps > 0 && !caller.token.empty()) tokens_[caller.token].tokens -= 1;
  if (rates_.session_sps > 0 && !session.empty()) {
    sessions_[session].tokens -= static_cast<double>(sequences);
  }
}

void RateLimits::Prune(Clock::time_point now) {
  if (now - pruned_ < kIdle) return;
  pruned_ = now;
  for (auto* m : {&connections_, &tokens_, &sessions_}) {
    for (auto it = m->begin(); it != m->end();) {
      it = now - it->second.at > kIdle ? m->erase(it) : std::next(it);
    }
  }
}

RateLimits::Clock::duration RateLimits::TryTakeLocked(const Caller& caller,
                                                      const std::string& session,
                                                      std::size_t sequences) {
  const auto now = now_();
  Prune(now);
  const auto wait = Wait(caller, session, now);
  if (wait <= Clock::duration::zero()) Take(caller, session, sequences);
  return wait;
}

absl::Status RateLimits::Admit(const Caller& caller, const std::string& session,
                               std::size_t sequences) {
  if (off()) return absl::OkStatus();
  std::lock_guard lock(mu_);
  const auto wait = TryTakeLocked(caller, session, sequences);
  if (wait > Clock::duration::zero()) {
    std::string what;
    if (rates_.connection_rps > 0 && connections_[caller.peer].tokens < 0) {
      what = absl::StrCat("this connection is over its ", rates_.connection_rps, " requests/s");
    } else if (rates_.token_rps > 0 && !caller.token.empty() && tokens_[caller.token].tokens < 0) {
      what = absl::StrCat("token ", caller.token, " is over its ", rates_.token_rps,
                          " requests/s (over all its connections)");
    } else {
      what =
          absl::StrCat("session '", session, "' is over its ", rates_.session_sps, " sequences/s");
    }
    return absl::ResourceExhaustedError(absl::StrCat(
        what, "; retry in ",
        std::chrono::duration_cast<std::chrono::milliseconds>(wait).count() + 1, " ms"));
  }
  return absl::OkStatus();
}

RateLimits::Clock::duration RateLimits::TryTake(const Caller& caller, const std::string& session,
                                                std::size_t sequences) {
  if (off()) return Clock::duration::zero();
  std::lock_guard lock(mu_);
  return TryTakeLocked(caller, session, sequences);
}

}  // namespace oldex::server
