// The error test of OLDEX's evidence rule (common/context/evidence.h): Fisher's exact one-sided
// tails against hand-computed hypergeometric values, and the window's alarm, shrink and cap.
#include "common/context/evidence.h"

#include <gtest/gtest.h>

#include <random>

namespace oldex::context {
namespace {

// Hand-computed: 0 of 40 errors before, 5 of 10 after.  Under one rate the 5 errors fall among
// 50 examples; P(all 5 in the 10 after) = C(10,5) / C(50,5) = 252 / 2,118,760.
TEST(Fisher, UpperTailIsTheHypergeometricTail) {
  EXPECT_NEAR(FisherUpperTail({0, 40}, {5, 10}), 252.0 / 2118760.0, 1e-15);
  // 1 of 4 before, 2 of 4 after: K = 3 errors among 8, 4 drawn.  P(X >= 2) = (C(3,2)C(5,2) +
  // C(3,3)C(5,1)) / C(8,4) = (30 + 5) / 70.
  EXPECT_NEAR(FisherUpperTail({1, 4}, {2, 4}), 35.0 / 70.0, 1e-12);
  // P(X <= 2) = 1 - P(X = 3) = 1 - C(5,1)/70.
  EXPECT_NEAR(FisherLowerTail({1, 4}, {2, 4}), 1 - 5.0 / 70.0, 1e-12);
  EXPECT_DOUBLE_EQ(FisherUpperTail({0, 0}, {3, 3}), 1.0);
  EXPECT_DOUBLE_EQ(FisherUpperTail({3, 10}, {0, 10}), 1.0);
}

TEST(Fisher, LargeSamplesStayFiniteAndOrdered) {
  const double a = FisherUpperTail({500, 10000}, {70, 1000});  // 5 % against 7 %
  const double b = FisherUpperTail({500, 10000}, {90, 1000});  // 5 % against 9 %
  EXPECT_GT(a, 0.0);
  EXPECT_LT(a, 0.01);
  EXPECT_LT(b, a);
  EXPECT_NEAR(FisherUpperTail({500, 10000}, {50, 1000}) + FisherLowerTail({501, 10000}, {49, 1000}),
              1.0, 1e-9);
}

// Far from the mode each term underflows a double; the tails are summed in log space.
TEST(Fisher, TailsFarFromTheModeAreRight) {
  EXPECT_GT(FisherUpperTail({1500, 5000}, {150, 5000}), 0.999999);  // the error fell: no rise
  EXPECT_LT(FisherLowerTail({1500, 5000}, {150, 5000}), 1e-100);    // a certain fall
  EXPECT_GT(FisherLowerTail({150, 5000}, {1500, 5000}), 0.999999);
  EXPECT_LT(FisherUpperTail({150, 5000}, {1500, 5000}), 1e-100);
}

TEST(ErrorWindow, TestsSplitsAtGeometricSizes) {
  EXPECT_TRUE(ErrorWindow::LaterSizes(1).empty());
  EXPECT_EQ(ErrorWindow::LaterSizes(2), (std::vector<std::size_t>{1}));
  EXPECT_EQ(ErrorWindow::LaterSizes(10), (std::vector<std::size_t>{1, 2, 3, 4, 6, 8}));
}

TEST(ErrorWindow, AJumpInErrorRaisesAnAlarmAtTheChange) {
  ErrorWindow w;
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(w.AddAndTest({5, 100}, 0.001).alarm);
  RiseTest t = w.AddAndTest({30, 100}, 0.001);
  ASSERT_TRUE(t.alarm);
  EXPECT_EQ(t.split, 10);
  EXPECT_EQ(t.before.errors, 50u);
  EXPECT_EQ(t.after.errors, 30u);
  EXPECT_LE(t.p_value, t.threshold);
  w.KeepFirst(static_cast<std::size_t>(t.split));
  EXPECT_EQ(w.Total().examples, 1000u);
}

TEST(ErrorWindow, LearningDropsTheOldErrorsInsteadOfAlarming) {
  ErrorWindow w;
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(w.AddAndTest({40, 100}, 0.001).alarm);
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(w.AddAndTest({5, 100}, 0.001).alarm);
  // The fall is significant: the 40 % iterations are gone, so 40 % again is a rise.
  EXPECT_LT(w.Total().rate(), 0.1);
  EXPECT_TRUE(w.AddAndTest({40, 100}, 0.001).alarm);
}

// A stationary error rate raises false alarms at no more than the stated rate per iteration:
// windows of up to 40 iterations of 50 examples at 10 % error, each ended by its first alarm (as
// an alarm ends a context), at delta 0.01.
TEST(ErrorWindow, FalseAlarmsStayBelowTheConfidence) {
  std::mt19937_64 rng(1);
  std::binomial_distribution<std::uint64_t> errors(50, 0.1);
  int alarms = 0, tests = 0;
  for (int run = 0; run < 4000; ++run) {
    ErrorWindow w;
    for (int i = 0; i < 40; ++i) {
      ++tests;
      if (w.AddAndTest({errors(rng), 50}, 0.01).alarm) {
        ++alarms;
        break;
      }
    }
  }
  EXPECT_LE(static_cast<double>(alarms) / tests, 0.01);
}

TEST(ErrorWindow, KeepsAtMostItsCap) {
  ErrorWindow w;
  for (std::size_t i = 0; i < ErrorWindow::kMaxIterations + 10; ++i) w.AddAndTest({1, 10}, 0.001);
  EXPECT_EQ(w.iterations().size(), ErrorWindow::kMaxIterations);
  EXPECT_EQ(w.AddAndTest({0, 0}, 0.001).split, 0);  // an empty iteration is not tested
}

}  // namespace
}  // namespace oldex::context
