// The joint map file, the speed code choice, and motion playback through the driver against
// the RCB-1 emulator on a real pseudo-terminal: the pose read back is the plan (within the
// servo's 1° resolution) when the pace allows it, the servo's error when it has one, and lost
// joints are neither commanded nor reported.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>

#include "robotd/body/body.h"
#include "robotd/body/joint_map.h"
#include "robotd/body/performer.h"
#include "robotd/serial/rcb1_emulator.h"

namespace oldex::robotd {
namespace {

TEST(JointMap, ReadsAFileAndMapsBothWays) {
  auto m = JointMap::FromYaml(YAML::Load(R"(
theta2: {board: 0, channel: 7, sign: -1, offset: 175, min: 5, max: 175}
theta3: {board: 0, channel: 9}
)"));
  ASSERT_TRUE(m.ok()) << m.status();
  const JointChannel* t2 = m->Find("theta2");
  ASSERT_NE(t2, nullptr);
  EXPECT_DOUBLE_EQ(t2->ToServo(40), 135);
  EXPECT_DOUBLE_EQ(t2->FromServo(135), 40);
  EXPECT_DOUBLE_EQ(t2->ToServo(-30), 175);  // clamped to the limit
  EXPECT_EQ(m->boards(), std::vector<int>{0});
  EXPECT_EQ(m->Find("theta3")->ToServo(120), 120);
}

TEST(JointMap, NamesWhatIsWrong) {
  auto expect = [](const char* yaml, const char* words) {
    auto m = JointMap::FromYaml(YAML::Load(yaml));
    ASSERT_FALSE(m.ok()) << yaml;
    EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(m.status().message().find(words), absl::string_view::npos) << m.status();
  };
  expect("theta2: {board: 0}", "joints.theta2: board and channel are required");
  expect("theta2: {board: 0, channel: 13}", "joints.theta2.channel is 13; 1..12");
  expect("theta2: {board: 0, channel: 1, sign: 2}", "joints.theta2.sign");
  expect("theta2: {board: 0, channel: 1, min: 100, max: 90}", "limits 100..90");
  expect("theta2: {board: 0, channel: 1, speed: 3}", "joints.theta2.speed: unknown field");
  expect("{a: {board: 0, channel: 1}, b: {board: 0, channel: 1}}", "already another joint's");
  expect("theta2: {board: x, channel: 1}", "joints.theta2");
  expect("[1, 2]", "a mapping");
}

TEST(Rcb1Speed, PicksTheSlowestCodeThatMakesIt) {
  EXPECT_EQ(rcb1::SpeedFor(0, 0.1), 7);
  EXPECT_EQ(rcb1::SpeedFor(5, 0.1), 7);    // 5 × 17.8 ms = 89 ms
  EXPECT_EQ(rcb1::SpeedFor(20, 0.1), 5);   // 20 × 3.8 ms = 76 ms; 20 × 8.6 ms is too slow
  EXPECT_EQ(rcb1::SpeedFor(100, 0.1), 0);  // nothing makes it: the fastest
}

behavior::JointSequence Plan(std::vector<double> t2, std::vector<double> t3) {
  behavior::JointSequence p;
  p.joints = {"theta2", "theta3"};
  p.angles = {std::move(t2), std::move(t3)};
  return p;
}

// The emulated servos' clock: the steady clock slowed to `time_scale` (1: real time).
rcb1::Rcb1Emulator::Clock ScaledClock(double time_scale) {
  return [time_scale] {
    const auto now = std::chrono::steady_clock::now().time_since_epoch();
    return std::chrono::duration<double>(now).count() * time_scale;
  };
}

// Rig: a performer over the driver over emulated boards on a pty, whose servos run on a clock
// slowed to `time_scale`, for a performance slowed as much (Performer's time_scale).
struct Rig {
  explicit Rig(rcb1::Rcb1Emulator::ServoError error = {}, double time_scale = 1)
      : pty({0, 1}, ScaledClock(time_scale), std::move(error)),
        driver(*SerialPort::Open(pty.path(), {})),
        performer(driver, JointMap::Defaults()) {}
  rcb1::PtyRcb1 pty;
  rcb1::Rcb1Driver driver;
  Performer performer;
};

TEST(Performer, ThePoseHeldIsThePlanAtAPaceTheServosMake) {
  // 10° a frame at 20 frames/s: the performer picks the slowest speed that makes a step in
  // 37.5 of the frame's 50 ms (36 ms), and reads the pose back at the frame's end.  In real
  // time that leaves 14 ms for the packets and the wake-ups, which a loaded machine's
  // scheduling delays have exceeded (the servos read back a frame behind); on a clock ten
  // times slower, servos and performance alike, the same pace leaves 140 ms.
  constexpr double kSlower = 0.1;
  Rig b({}, kSlower);
  ASSERT_TRUE(b.pty.ok());
  const auto plan = Plan({10, 20, 30, 40.4, 50}, {170, 160, 150, 140, 130.6});
  auto body = b.performer.Perform(plan, {.frames_per_second = 20, .time_scale = kSlower}, {});
  ASSERT_TRUE(body.ok()) << body.status();
  ASSERT_EQ(body->joints, plan.joints);
  for (std::size_t j = 0; j < 2; ++j) {
    for (std::size_t f = 0; f < 5; ++f) {
      EXPECT_NEAR(body->angles[j][f], plan.angles[j][f], 0.5) << j << "," << f;
    }
  }
  // The arm's channels moved, the rest of the board held (channel 7 = theta2, 9 = theta3).
  const rcb1::Positions now = b.pty.Current(0);
  EXPECT_EQ(now[6], 50);
  EXPECT_EQ(now[8], 131);
  EXPECT_EQ(now[0], 90);
}

TEST(Performer, ServosTooSlowForTheStepShowIt) {
  Rig b;
  // 110° in one 50 ms frame: the fastest servo covers about 18° of it.
  auto body = b.performer.Perform(Plan({0, 0}, {150, 40}), {.frames_per_second = 20}, {});
  ASSERT_TRUE(body.ok()) << body.status();
  EXPECT_GT(body->angles[1][1], 100);
  EXPECT_LT(body->angles[1][1], 150);
}

TEST(Performer, AServoErrorIsWhatTheBodyShows) {
  Rig b([](int, int channel, double) { return channel == 6 ? 3.0 : 0.0; });
  auto body = b.performer.Perform(Plan({40, 50}, {120, 120}), {.frames_per_second = 20}, {});
  ASSERT_TRUE(body.ok()) << body.status();
  EXPECT_NEAR(body->angles[0][0], 43, 0.5);
  EXPECT_NEAR(body->angles[0][1], 53, 0.5);
  EXPECT_NEAR(body->angles[1][1], 120, 0.5);
}

TEST(Performer, LostJointsAreNeitherCommandedNorReported) {
  Rig b;
  auto body = b.performer.Perform(Plan({40, 60}, {40, 40}), {.frames_per_second = 20}, {"theta3"});
  ASSERT_TRUE(body.ok()) << body.status();
  EXPECT_EQ(body->joints, std::vector<std::string>{"theta2"});
  EXPECT_EQ(b.pty.Current(0)[8], 90);  // the elbow's channel never moved
}

TEST(Performer, MissingPlanValuesHoldAndErrorsAreClear) {
  Rig b;
  auto body =
      b.performer.Perform(Plan({40, std::nan("")}, {120, 120}), {.frames_per_second = 20}, {});
  ASSERT_TRUE(body.ok()) << body.status();
  EXPECT_NEAR(body->angles[0][1], 40, 0.5);
  EXPECT_EQ(b.performer.Perform(Plan({}, {}), {}, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(b.performer.Perform(Plan({1}, {1}), {.frames_per_second = 0}, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(Performer, ADeadLineIsUnavailable) {
  auto pty = std::make_unique<rcb1::PtyRcb1>(std::vector<int>{0});
  rcb1::Rcb1Driver driver(*SerialPort::Open(pty->path(), {}), {.tries = 2});
  Performer p(driver, JointMap::Defaults());
  pty->DropReplies(100);
  EXPECT_EQ(p.Perform(Plan({1}, {1}), {}, {}).status().code(), absl::StatusCode::kUnavailable);
}

TEST(Body, GoesThroughItsLifecycleAndRefusesOutOfTurn) {
  Body body(BodyOptions{});  // emulated boards
  EXPECT_EQ(body.state(), LifecycleState::kUnconfigured);
  auto refused = body.Perform(Plan({1}, {1}), 20, {});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("perform needs a body that is active; it is "
                                            "unconfigured"),
            absl::string_view::npos)
      << refused.status();
  EXPECT_EQ(body.Activate().code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(body.Configure().ok());
  EXPECT_EQ(body.state(), LifecycleState::kInactive);
  EXPECT_EQ(body.line().rfind("/dev/pts/", 0), 0u) << body.line();
  EXPECT_EQ(body.Perform(Plan({1}, {1}), 20, {}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(body.Activate().ok());
  auto held = body.Perform(Plan({30, 31}, {150, 150}), 20, {});
  ASSERT_TRUE(held.ok()) << held.status();
  EXPECT_NEAR(held->angles[0][1], 31, 0.5);
  EXPECT_EQ(body.Cleanup().code(), absl::StatusCode::kFailedPrecondition);  // active
  ASSERT_TRUE(body.Deactivate().ok());
  EXPECT_EQ(body.Perform(Plan({1}, {1}), 20, {}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(body.Cleanup().ok());
  EXPECT_EQ(body.line(), "");
  ASSERT_TRUE(body.Configure().ok());  // and again
}

TEST(Body, ConfigureFailsClearlyWithoutBoards) {
  Body missing({.serial = "/dev/oldex-no-such-line"});
  const absl::Status s = missing.Configure();
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(missing.state(), LifecycleState::kUnconfigured);
  rcb1::PtyRcb1 board0({0});  // the map wants board 0 only; ask for a board that is not there
  auto map = JointMap::FromYaml(YAML::Load("theta2: {board: 3, channel: 1}"));
  Body silent({.serial = board0.path(), .joints = *map});
  const absl::Status t = silent.Configure();
  EXPECT_EQ(t.code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(t.message().find("RCB-1 board 3 on " + board0.path() + " does not answer"),
            absl::string_view::npos)
      << t;
}

}  // namespace
}  // namespace oldex::robotd
