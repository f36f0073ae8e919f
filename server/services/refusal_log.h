// refusal_log.h — a log line for the calls the server refuses, without letting a client that
// repeats a refused call flood the log.
//
//   RefusalLog log;                                  // one line per kind per 10 s
//   log.Refused("/oldex.v1.Learner/Train", "ipv4:127.0.0.1:5000", status);
//
// A refusal is a call that ends with a status other than OK, CANCELLED (a client that went
// away refused nothing) or a redirect to the session's owner (NamesOwner, grpc_status.h:
// routing).  The first refusal of a kind — its method and status code — is logged at once
// (warn): "/oldex.v1.Learner/Train from ipv4:127.0.0.1:5000 refused: NOT_FOUND: no session
// named 'x'".  Further ones of that kind within `every` of its last line are held back and
// counted, and the kind's next line ends with how many were ("; 41 more like it held back").
// Kinds past the first kMaxKinds (a client calling made-up method names, which the server
// refuses UNIMPLEMENTED, say) share one kind per code, so neither the log nor the table grows
// without bound.  The server's interceptor calls it for every call (CallCounting, metrics.h)
// but its streams, which call it as they finish (queued_stream.h).  Thread-safe.
#pragma once

#include <grpcpp/support/status.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>

namespace oldex::server {

class RefusalLog {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr std::size_t kMaxKinds = 128;  // the server has about 35 methods

  // `now` is the clock the window is measured on (tests pass their own).
  explicit RefusalLog(Clock::duration every = std::chrono::seconds(10),
                      std::function<Clock::time_point()> now = Clock::now)
      : every_(every), now_(std::move(now)) {}

  // Refused logs (or holds back) `status` as the end of a call of `method` from `peer`, unless
  // it is no refusal (above).  Give it the status before the owner's address is moved out of
  // its details (OwnerIntoTrailer).
  void Refused(std::string_view method, std::string_view peer, const grpc::Status& status);

 private:
  struct Kind {
    Clock::time_point last_line;
    std::uint64_t held = 0;  // refusals since last_line, not logged
  };

  const Clock::duration every_;
  const std::function<Clock::time_point()> now_;
  std::mutex mu_;
  std::map<std::pair<std::string, int>, Kind> kinds_;  // by method and code
};

}  // namespace oldex::server
