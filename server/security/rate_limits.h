// rate_limits.h — per-connection, per-token and per-session rates, so that one client that
// floods the server cannot starve the others (docs/server.md, "Limits").
//
// Each connection (gRPC peer) may make `connection_rps` requests per second, each token
// `token_rps` over all the connections that carry it (so opening more connections does not
// multiply a client's budget), and each session may take `session_sps` sequences per second,
// each with a burst of one second's worth; 0 turns a limit off, and a call without a token
// (auth off) has no token bucket.  The buckets run on debt: a request is admitted while its bucket
// is not in debt and then pays in full, so a request larger than a second's worth still gets
// through, once.
//
//  - Admit (unary calls): RESOURCE_EXHAUSTED, with the wait before a retry would be admitted,
//    when either bucket is in debt; nothing is taken then.
//  - TryTake (the training streams, StreamTrain and robot links, which must not block a
//    reaction): takes when both buckets are out of debt, else says how long until they are; the
//    stream reads nothing meanwhile, so HTTP/2 flow control slows the client down instead of
//    failing it.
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

// Rates: the limits (0 = off).
struct Rates {
  double connection_rps = 0;  // requests per second per connection
  double token_rps = 0;       // requests per second per token, over all its connections
  double session_sps = 0;     // sequences per second per session
};

// Caller: whose buckets a request draws on.
struct Caller {
  std::string peer;   // the connection (grpc::ServerContext::peer())
  std::string token;  // the token's id; empty without one
};

class RateLimits {
 public:
  using Clock = std::chrono::steady_clock;
  // `now` is the clock the buckets run on (tests pass their own).
  explicit RateLimits(Rates rates, std::function<Clock::time_point()> now = Clock::now)
      : rates_(rates), now_(std::move(now)) {}

  // Admit: OK once taken; RESOURCE_EXHAUSTED naming the bucket and the wait otherwise.  A
  // `session` of "" draws on no session's bucket.
  absl::Status Admit(const Caller& caller, const std::string& session, std::size_t sequences);
  // TryTake: zero once taken; otherwise the wait before a retry can be admitted (nothing taken).
  Clock::duration TryTake(const Caller& caller, const std::string& session, std::size_t sequences);

 private:
  struct Bucket {
    bool fresh = true;  // made by this call: it starts full
    double tokens = 0;
    Clock::time_point at{};
  };
  // Refill brings `b` to `now` at `rate` (capacity: one second's worth) and returns how long
  // until it is out of debt (zero when it is not in debt).
  static Clock::duration Refill(Bucket& b, double rate, Clock::time_point now);
  bool off() const {
    return rates_.connection_rps <= 0 && rates_.token_rps <= 0 && rates_.session_sps <= 0;
  }
  // Wait: how long until all of the call's buckets are out of debt; creates them.
  Clock::duration Wait(const Caller& caller, const std::string& session, Clock::time_point now);
  void Take(const Caller& caller, const std::string& session, std::size_t sequences);
  // TryTakeLocked: TryTake, under mu_.
  Clock::duration TryTakeLocked(const Caller& caller, const std::string& session,
                                std::size_t sequences);
  void Prune(Clock::time_point now);

  const Rates rates_;
  const std::function<Clock::time_point()> now_;
  std::mutex mu_;
  std::map<std::string, Bucket> connections_, tokens_, sessions_;
  Clock::time_point pruned_{};
};

}  // namespace oldex::server
