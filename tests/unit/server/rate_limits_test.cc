// RateLimits (server/security/rate_limits.h) on a clock the test moves: the burst, the refill rate,
// the debt of a large request, the wait it names, and buckets that are per connection and per
// session.  The integration test (tests/integration/limits_test.cc) shows the same through a
// real server; this one pins the numbers.
#include "server/security/rate_limits.h"

#include <gtest/gtest.h>

namespace oldex::server {
namespace {

using std::chrono::milliseconds;

class RateLimitsTest : public ::testing::Test {
 protected:
  RateLimits::Clock::time_point now_{};  // the clock's epoch: any time point works
  std::function<RateLimits::Clock::time_point()> clock_ = [this] { return now_; };
  // Admitted: how many of `calls` one-request calls on `peer` are admitted at the current time.
  static int Admitted(RateLimits& r, const std::string& peer, int calls) {
    int ok = 0;
    for (int i = 0; i < calls; ++i) ok += r.Admit({peer}, "", 1).ok();
    return ok;
  }
};

TEST_F(RateLimitsTest, AConnectionGetsOneSecondsWorthAtOnceThenItsRate) {
  RateLimits r({.connection_rps = 20}, clock_);
  // A full bucket of 20, and the call that takes it to 0 still passes (a bucket not in debt
  // admits): 21, then nothing until the debt is paid.
  EXPECT_EQ(Admitted(r, "a", 100), 21);
  now_ += milliseconds(49);
  EXPECT_EQ(Admitted(r, "a", 10), 0);  // -1 + 0.98 is still debt
  now_ += milliseconds(1);
  EXPECT_EQ(Admitted(r, "a", 10), 1);  // 50 ms pays 1 request at 20/s
  now_ += milliseconds(500);
  EXPECT_EQ(Admitted(r, "a", 100), 10);  // 10 refilled; the 10th takes it from 0 to -1
  now_ += std::chrono::seconds(60);      // idle: the bucket refills to one second's worth only
  EXPECT_EQ(Admitted(r, "a", 100), 21);
}

TEST_F(RateLimitsTest, ARefusalNamesTheWaitAndTakesNothing) {
  RateLimits r({.connection_rps = 20}, clock_);
  ASSERT_EQ(Admitted(r, "a", 21), 21);
  const absl::Status s = r.Admit({"a"}, "", 1);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(s.message(), "this connection is over its 20 requests/s; retry in 51 ms");
  // The refusals took nothing: 50 ms later one request passes, as if they had not been made.
  for (int i = 0; i < 50; ++i) EXPECT_FALSE(r.Admit({"a"}, "", 1).ok());
  now_ += milliseconds(50);
  EXPECT_TRUE(r.Admit({"a"}, "", 1).ok());
}

TEST_F(RateLimitsTest, EachConnectionAndEachSessionHasItsOwnBucket) {
  RateLimits r({.connection_rps = 20, .session_sps = 100}, clock_);
  EXPECT_EQ(Admitted(r, "a", 100), 21);
  EXPECT_EQ(Admitted(r, "b", 100), 21);  // a's debt is not b's
  // Sessions: 100 sequences/s each, whatever the connection.
  EXPECT_TRUE(r.Admit({"c"}, "s", 100).ok());  // 100 - 100 = 0: not in debt
  EXPECT_TRUE(r.Admit({"d"}, "s", 1).ok());    // -1: 10 ms of debt at 100/s
  const absl::Status s = r.Admit({"d"}, "s", 1);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(s.message(), "session 's' is over its 100 sequences/s; retry in 11 ms");
  EXPECT_TRUE(r.Admit({"d"}, "t", 1).ok());
}

// A token's budget is the same over any number of connections: a client that opens more
// connections gets no more; another token, and a call without one, are not charged for it.
TEST_F(RateLimitsTest, ATokenHasOneBudgetOverAllItsConnections) {
  RateLimits r({.connection_rps = 20, .token_rps = 10}, clock_);
  int admitted = 0;
  for (int c = 0; c < 5; ++c) {
    for (int i = 0; i < 10; ++i)
      admitted += r.Admit({"conn-" + std::to_string(c), "t1"}, "", 1).ok();
  }
  EXPECT_EQ(admitted, 11)
      << "10 at once and the one that takes the bucket to 0... over 5 connections";
  const absl::Status s = r.Admit({"conn-9", "t1"}, "", 1);
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(s.message(),
            "token t1 is over its 10 requests/s (over all its connections); retry in 101 ms");
  EXPECT_TRUE(r.Admit({"conn-9", "t2"}, "", 1).ok()) << "another token has its own budget";
  EXPECT_TRUE(r.Admit({"conn-9"}, "", 1).ok()) << "a call without a token has no token bucket";
  EXPECT_GT(r.TryTake({"conn-8", "t1"}, "s", 1), RateLimits::Clock::duration::zero())
      << "streams draw on the same budget";
  now_ += milliseconds(100);
  EXPECT_TRUE(r.Admit({"conn-8", "t1"}, "", 1).ok()) << "100 ms pays 1 request at 10/s";
}

TEST_F(RateLimitsTest, ARequestLargerThanASecondsWorthPassesOnceAndPaysItsDebt) {
  RateLimits r({.session_sps = 100}, clock_);
  EXPECT_TRUE(r.TryTake({"a"}, "s", 250) == RateLimits::Clock::duration::zero());
  // 100 - 250 = -150: 1.5 s of debt.
  EXPECT_EQ(std::chrono::duration_cast<milliseconds>(r.TryTake({"a"}, "s", 1)), milliseconds(1500));
  now_ += milliseconds(1000);
  EXPECT_EQ(std::chrono::duration_cast<milliseconds>(r.TryTake({"a"}, "s", 1)), milliseconds(500));
  now_ += milliseconds(500);
  EXPECT_TRUE(r.TryTake({"a"}, "s", 1) == RateLimits::Clock::duration::zero());
}

TEST_F(RateLimitsTest, ZeroTurnsALimitOff) {
  RateLimits r({}, clock_);
  EXPECT_EQ(Admitted(r, "a", 1000), 1000);
  EXPECT_TRUE(r.TryTake({"a"}, "s", 1000000) == RateLimits::Clock::duration::zero());
}

}  // namespace
}  // namespace oldex::server
