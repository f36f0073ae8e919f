// oldex-robotd's offline subcommands as a user runs them: render → detect, and the RCB-1
// emulator on a pty driven by `servo`.
#include <gtest/gtest.h>

#include <sstream>

#include "nlohmann/json.hpp"
#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"
#include "tests/testing/wait.h"

namespace {

using Robotd = oldex::testing::ScratchDir;
using oldex::testing::RunCommand;

// ReadsUntil runs `command` until it prints `expected` (10 s at most); on a timeout, the
// failure names the last output.
::testing::AssertionResult ReadsUntil(const std::string& command, const std::string& expected) {
  std::string last;
  if (oldex::testing::WaitUntil(
          [&] {
            last = RunCommand(command).out;
            return last == expected;
          },
          std::chrono::seconds(10), std::chrono::milliseconds(50))) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "`" << command << "` printed '" << last << "' for 10 s, not '" << expected << "'";
}

TEST_F(Robotd, RenderThenDetectRecoversTheArmAngles) {
  const std::string png = (dir_ / "pose.png").string();
  auto r = RunCommand(std::string(ROBOTD) + " render --right 40,140 --left 90,160 --out " + png +
                      " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("right_hand "), std::string::npos) << r.out;
  r = RunCommand(std::string(ROBOTD) + " detect " + png + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["arms"]["right"]["theta2"].get<double>(), 40, 1);
  EXPECT_NEAR(j["arms"]["right"]["theta3"].get<double>(), 140, 1);
  EXPECT_NEAR(j["arms"]["left"]["theta2"].get<double>(), 90, 1);
  EXPECT_EQ(j["landmarks"].size(), 12u);
  // A hidden hand: missing, and no angle for that arm.
  r = RunCommand(std::string(ROBOTD) + " render --hide right_hand --out " + png +
                 " >/dev/null && " + ROBOTD + " detect " + png);
  const auto k = nlohmann::json::parse(r.out);
  EXPECT_TRUE(k["landmarks"]["right_hand"].is_null());
  EXPECT_TRUE(k["arms"]["right"].is_null());
  r = RunCommand(std::string(ROBOTD) + " render --right 40 --out " + png + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("THETA2,THETA3"), std::string::npos) << r.out;
}

TEST_F(Robotd, ServoCommandsDriveTheEmulatedBoardsOverAPty) {
  oldex::testing::ChildProcess emulator({ROBOTD, "emulate-rcb1"}, "/dev/");
  ASSERT_TRUE(emulator.started()) << emulator.log();
  const std::string pty = "/dev/" + emulator.ready_line();
  const std::string servo = std::string(ROBOTD) + " servo --serial " + pty;
  auto r = RunCommand(servo + " set 3=120 9=60 --speed 0 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // The servos move at their speed (30° at speed 0 ≈ 0.1 s): read until they are there.
  EXPECT_TRUE(ReadsUntil(servo + " read 2>&1", "90 90 120 90 90 90 90 90 60 90 90 90\n"));
  r = RunCommand(servo + " --board 7 read 2>&1");  // no such board on the line
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("failed 4 tries"), std::string::npos) << r.out;
  r = RunCommand(std::string(ROBOTD) + " servo --serial /dev/oldex-none read 2>&1");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(emulator.Stop(), 0) << emulator.log();
}

TEST_F(Robotd, FramesToASequenceThroughDetectAndAngles) {
  // A teacher raising its arm over 10 frames, one frame with the hand hidden (repaired).
  std::string pngs;
  for (int i = 0; i < 10; ++i) {
    const std::string png = (dir_ / ("f" + std::to_string(i) + ".png")).string();
    const std::string hide = i == 6 ? " --hide right_hand" : "";
    auto r = RunCommand(std::string(ROBOTD) + " render --right " + std::to_string(10 * i) + ",150" +
                        hide + " --out " + png + " >/dev/null 2>&1");
    ASSERT_EQ(r.exit_code, 0);
    pngs += " " + png;
  }
  auto r = RunCommand(std::string(ROBOTD) + " detect" + pngs + " | " + ROBOTD +
                      " angles --fps 10 --frames 4 --label cheer 2>" + (dir_ / "err").string());
  ASSERT_EQ(r.exit_code, 0) << r.out << oldex::testing::ReadFile(dir_ / "err");
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["label"], "cheer");
  EXPECT_EQ(j["joint_names"], nlohmann::json::array({"theta2", "theta3"}));
  ASSERT_EQ(j["frames"].size(), 4u);
  EXPECT_NEAR(j["frames"][3]["positions_deg"][0].get<double>(), 90, 1);
  EXPECT_NEAR(j["frames"][2]["positions_deg"][1].get<double>(), 150, 1);
  EXPECT_NE(oldex::testing::ReadFile(dir_ / "err").find("theta3: 1 missing"), std::string::npos);
  r = RunCommand("echo '{}' | " + std::string(ROBOTD) + " angles 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("stdin:1: not a line of `oldex-robotd detect`"), std::string::npos) << r.out;
}

TEST_F(Robotd, AHeartToHeartCsvPlaysAndStoresOnTheBoards) {
  oldex::testing::ChildProcess emulator({ROBOTD, "emulate-rcb1"}, "/dev/");
  ASSERT_TRUE(emulator.started()) << emulator.log();
  const std::string servo = std::string(ROBOTD) + " servo --serial /dev/" + emulator.ready_line();
  // Home is 90 everywhere on the emulator; channel 3 +30, channel 14 (board 1 channel 2) -20,
  // 225 = keep home.
  std::string row = "0,0,2";
  for (int c = 1; c <= 24; ++c) row += c == 3 ? ",30" : c == 14 ? ",-20" : ",225";
  const auto csv = Write("wave.csv", "name,x,speed,ch...\n" + row + "\n" + row + "\n");
  auto r = RunCommand(servo + " play-csv " + csv.string() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, "played 2 poses\n");
  EXPECT_TRUE(ReadsUntil(servo + " read", "90 90 120 90 90 90 90 90 90 90 90 90\n"));
  EXPECT_TRUE(ReadsUntil(servo + " --board 1 read", "90 70 90 90 90 90 90 90 90 90 90 90\n"));
  r = RunCommand(servo + " play-csv " + csv.string() + " --store 5 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, "stored 2 poses as motion 5\n");
  r = RunCommand(servo + " play-csv " + Write("bad.csv", "h\n0,0,9,1\n").string() + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("bad.csv:2: 4 columns"), std::string::npos) << r.out;
  EXPECT_EQ(emulator.Stop(), 0) << emulator.log();
}

}  // namespace
