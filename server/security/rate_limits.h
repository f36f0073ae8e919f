// rate_limits.h — per-connection and per-session rates, so that one client that floods the
// server cannot starve the others (docs/server.md, "Limits").
//
// Each connection (gRPC peer) may make `connection_rps` requests per second and each session
// may take `session_sps` sequences per second, each with a burst of one second's worth; 0 turns
// a limit off.  The buckets run on debt: a request is admitted while its bucket is not in debt
// and then pays in full, so a request larger than a second's worth still gets through, once.
//
//  - Admit (unary calls): RESOURCE_EXHAUSTED, with the wait before a retry would be admitted,
//    when either bucket is in debt; nothing is taken then.
//  - Pace (robot links): waits until both buckets are out of debt, then takes.  The link is
//    not read meanwhile, so HTTP/2 flow control slows the client down instead of failing it.
//  - TryTake (training streams, which must not block a reaction): takes when both buckets are
//    out of debt, else says how long until they are; the stream reads nothing meanwhile.
//
// Buckets of connections idle for a minute are dropped.  Thread-safe.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "absl/status/status.h"

namespace oldex::server {

class RateLimits {
 public:
  using Clock = std::chrono::steady_clock;
  // `now` is the clock the buckets run on (tests pass their own).  Pace sleeps in real time
  // until the clock has moved on: with a clock that does not advance by itself, it never returns.
  RateLimits(double connection_rps, double session_sps,
             std::function<Clock::time_point()> now = Clock::now)
      : connection_rps_(connection_rps), session_sps_(session_sps), now_(std::move(now)) {}

  absl::Status Admit(const std::string& peer, const std::string& session, std::size_t sequences);
  void Pace(const std::string& peer, const std::string& session, std::size_t sequences);
  // TryTake: zero once taken; otherwise the wait before a retry can be admitted (nothing taken).
  Clock::duration TryTake(const std::string& peer, const std::string& session,
                          std::size_t sequences);

 private:
  struct Bucket {
    bool fresh = true;  // made by this call: it starts full
    double tokens = 0;
    Clock::time_point at{};
  };
  // Refill brings `b` to `now` at `rate` (capacity: one second's worth) and returns how long
  // until it is out of debt (zero when it is not in debt).
  static Clock::duration Refill(Bucket& b, double rate, Clock::time_point now);
  // Wait: how long until both of the call's buckets are out of debt; creates them.
  Clock::duration Wait(const std::string& peer, const std::string& session, Clock::time_point now);
  void Take(const std::string& peer, const std::string& session, std::size_t sequences);
  void Prune(Clock::time_point now);

  const double connection_rps_, session_sps_;
  const std::function<Clock::time_point()> now_;
  std::mutex mu_;
  std::map<std::string, Bucket> connections_, sessions_;
  Clock::time_point pruned_{};
};

}  // namespace oldex::server
