// oldex-robotd's offline subcommands as a user runs them: render → detect, and the RCB-1
// emulator on a pty driven by `servo`.
#include <gtest/gtest.h>

#include <sstream>

#include "nlohmann/json.hpp"
#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"

namespace {

using Robotd = oldex::testing::ScratchDir;
using oldex::testing::RunCommand;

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
  usleep(300000);  // 30° at speed 0 takes ~0.1 s
  r = RunCommand(servo + " read 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, "90 90 120 90 90 90 90 90 60 90 90 90\n");
  r = RunCommand(servo + " --board 7 read 2>&1");  // no such board on the line
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("failed 4 tries"), std::string::npos) << r.out;
  r = RunCommand(std::string(ROBOTD) + " servo --serial /dev/oldex-none read 2>&1");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(emulator.Stop(), 0) << emulator.log();
}

}  // namespace
