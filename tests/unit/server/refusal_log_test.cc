// RefusalLog: one line for the first refusal of a kind (method and code), the repeats within
// the window held back and counted in the kind's next line, and the ends that are no refusal
// (OK, CANCELLED, a redirect to the session's owner) not logged.  On a clock of the test's own, so
// nothing depends on timing.
#include "server/services/refusal_log.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "server/services/grpc_status.h"
#include "server/sessions/redirect.h"

namespace oldex::server {
namespace {

using Clock = RefusalLog::Clock;

// Lines: what spdlog's default logger writes meanwhile, one string per line (the message only).
class Lines {
 public:
  Lines() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out_);
    sink->set_pattern("%l %v");
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("test", sink));
  }
  ~Lines() { spdlog::set_default_logger(previous_); }
  std::vector<std::string> Get() const {
    std::vector<std::string> lines;
    std::istringstream in(out_.str());
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }

 private:
  std::ostringstream out_;
  std::shared_ptr<spdlog::logger> previous_;
};

constexpr char kTrain[] = "/oldex.v1.Learner/Train";
constexpr char kClassify[] = "/oldex.v1.Learner/Classify";
constexpr char kPeer[] = "ipv4:127.0.0.1:5000";

TEST(RefusalLog, LogsTheFirstOfAKindAtOnceAndCountsTheRepeatsInItsNextLine) {
  Lines lines;
  Clock::time_point now{};
  RefusalLog log(std::chrono::seconds(10), [&] { return now; });
  const grpc::Status missing(grpc::StatusCode::NOT_FOUND, "no session 'x'");
  log.Refused(kTrain, kPeer, missing);
  ASSERT_EQ(lines.Get(), std::vector<std::string>{
                             "warning /oldex.v1.Learner/Train from ipv4:127.0.0.1:5000 refused: "
                             "NOT_FOUND: no session 'x'"});
  for (int i = 0; i < 41; ++i) {
    now += std::chrono::milliseconds(200);  // 8.2 s in all: within the window
    log.Refused(kTrain, kPeer, missing);
  }
  EXPECT_EQ(lines.Get().size(), 1u) << "repeats within the window are held back";
  // Another kind, by method or by code, is logged at once.
  log.Refused(kClassify, kPeer, missing);
  log.Refused(kTrain, kPeer, grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "bad angle"));
  ASSERT_EQ(lines.Get().size(), 3u);
  EXPECT_EQ(lines.Get()[1],
            "warning /oldex.v1.Learner/Classify from ipv4:127.0.0.1:5000 refused: NOT_FOUND: no "
            "session 'x'");
  EXPECT_EQ(lines.Get()[2],
            "warning /oldex.v1.Learner/Train from ipv4:127.0.0.1:5000 refused: INVALID_ARGUMENT: "
            "bad angle");
  // Ten seconds after the kind's last line, the next one is logged, with the count held back.
  now = Clock::time_point{} + std::chrono::seconds(10);
  log.Refused(kTrain, "ipv4:127.0.0.1:6000", missing);
  ASSERT_EQ(lines.Get().size(), 4u);
  EXPECT_EQ(lines.Get()[3],
            "warning /oldex.v1.Learner/Train from ipv4:127.0.0.1:6000 refused: NOT_FOUND: no "
            "session 'x'; 41 more like it held back");
  // The count starts again from that line.
  now += std::chrono::seconds(10);
  log.Refused(kTrain, kPeer, missing);
  ASSERT_EQ(lines.Get().size(), 5u);
  EXPECT_EQ(lines.Get()[4].find("held back"), std::string::npos) << lines.Get()[4];
}

TEST(RefusalLog, KindsPastTheFirstFewShareOnePerCode) {
  // A client calling made-up method names: each is a kind of its own up to kMaxKinds, then they
  // share one per code, so the log and the table stay bounded.
  Lines lines;
  Clock::time_point now{};
  RefusalLog log(std::chrono::seconds(10), [&] { return now; });
  const grpc::Status unknown(grpc::StatusCode::UNIMPLEMENTED, "");
  const std::size_t calls = RefusalLog::kMaxKinds + 200;
  for (std::size_t i = 0; i < calls; ++i) log.Refused("/x.Y/M" + std::to_string(i), kPeer, unknown);
  EXPECT_EQ(lines.Get().size(), RefusalLog::kMaxKinds + 1);
  EXPECT_EQ(lines.Get().back(), "warning /x.Y/M" + std::to_string(RefusalLog::kMaxKinds) +
                                    " from ipv4:127.0.0.1:5000 refused: UNIMPLEMENTED: ");
  // Another code past the limit gets a shared kind of its own.
  log.Refused("/x.Y/Other", kPeer, grpc::Status(grpc::StatusCode::NOT_FOUND, "no"));
  log.Refused("/x.Y/Another", kPeer, grpc::Status(grpc::StatusCode::NOT_FOUND, "no"));
  EXPECT_EQ(lines.Get().size(), RefusalLog::kMaxKinds + 2);
  // A kind seen before the limit keeps its own window and count.
  now += std::chrono::seconds(10);
  log.Refused("/x.Y/M0", kPeer, unknown);
  log.Refused("/x.Y/M" + std::to_string(calls), kPeer, unknown);
  ASSERT_EQ(lines.Get().size(), RefusalLog::kMaxKinds + 4);
  EXPECT_EQ(lines.Get()[RefusalLog::kMaxKinds + 2],
            "warning /x.Y/M0 from ipv4:127.0.0.1:5000 refused: UNIMPLEMENTED: ");
  EXPECT_EQ(lines.Get()[RefusalLog::kMaxKinds + 3],
            "warning /x.Y/M" + std::to_string(calls) +
                " from ipv4:127.0.0.1:5000 refused: UNIMPLEMENTED: ; 199 more like it held back");
}

TEST(RefusalLog, OkCancelledAndRedirectsAreNoRefusals) {
  Lines lines;
  RefusalLog log;
  log.Refused(kTrain, kPeer, grpc::Status::OK);
  log.Refused(kTrain, kPeer, grpc::Status(grpc::StatusCode::CANCELLED, "the client went away"));
  // A session served by another server: the client is sent there (routing, not a refusal).
  const grpc::Status redirect = ToGrpc(OwnedElsewhere("s", "10.0.0.2:50051"));
  ASSERT_EQ(redirect.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  log.Refused(kTrain, kPeer, redirect);
  EXPECT_TRUE(lines.Get().empty());
  // The same code without an owner is a refusal.
  log.Refused(kTrain, kPeer, grpc::Status(grpc::StatusCode::FAILED_PRECONDITION, "skips ahead"));
  EXPECT_EQ(lines.Get().size(), 1u);
}

}  // namespace
}  // namespace oldex::server
