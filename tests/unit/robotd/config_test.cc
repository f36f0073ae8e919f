// robot.yaml as LoadDaemonConfig reads it: the documented file, and what it refuses (each found
// by an audit of unseen input, where the refusal was missing: a key with no value became the
// text "null", of two equal keys the first silently won, and a servo error sign for no joint
// was ignored).
#include <gtest/gtest.h>

#include "robotd/daemon.h"
#include "tests/testing/scratch_dir.h"

namespace oldex::robotd {
namespace {

using RobotYaml = oldex::testing::ScratchDir;

TEST_F(RobotYaml, TheDeployedFileLoads) {
  auto c = LoadDaemonConfig(OLDEX_SOURCE_DIR "/deploy/robotd/robot.yaml");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->robot_id, "r1");
  EXPECT_EQ(c->session, "demo");
}

// The file is read over the settings given before it ($OLDEX_SERVER, in oldex-robotd run): the
// keys it has replace them, the others keep them (the environment's server was dropped
// whenever --config was given, even by a file without `server:`).
TEST_F(RobotYaml, TheFileReplacesOnlyTheSettingsItHas) {
  DaemonConfig base;
  base.server = "from-env:7000";
  base.session = "kept";
  auto c = LoadDaemonConfig(Write("a.yaml", "robot_id: r2\n").string(), base);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->server, "from-env:7000");
  EXPECT_EQ(c->session, "kept");
  EXPECT_EQ(c->robot_id, "r2");
  c = LoadDaemonConfig(Write("b.yaml", "server: from-file:7001\n").string(), base);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->server, "from-file:7001");
}

TEST_F(RobotYaml, RefusesKeysWithoutValuesKeysGivenTwiceAndOddSettings) {
  const struct {
    const char* yaml;
    const char* says;
  } cases[] = {
      {"robot_id: ~\n", "robot_id: no value (leave the key out for the default)"},
      {"session:\n", "session: no value"},
      {"camera: null\n", "camera: no value"},
      {"robot_id: a\nsession: s\nrobot_id: b\n", "robot_id: given twice"},
      {"render: {blur: 3, blur: 5}\n", "render.blur: given twice"},
      {"- a\n- b\n", "the file must be a mapping of keys to values"},
      {"tls: [1, 2]\n", "tls must be a mapping"},
      // A sign for a joint the body does not have was ignored; any factor passed as a sign.
      {"servo_error: {sign: {theta22: 1}}\n", "servo_error.sign.theta22: not a joint"},
      {"servo_error: {sign: {theta2: 2}}\n", "servo_error.sign.theta2 is 2; 1 or -1"},
  };
  for (const auto& k : cases) {
    const auto path = Write("robot.yaml", k.yaml);
    const auto c = LoadDaemonConfig(path.string());
    ASSERT_FALSE(c.ok()) << k.yaml;
    EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument) << k.yaml;
    EXPECT_NE(c.status().message().find(path.string() + ": "), std::string::npos) << c.status();
    EXPECT_NE(c.status().message().find(k.says), std::string::npos) << c.status();
  }
  // The checks of values: render's blur and noise within what the renderer takes.
  for (const char* render : {"{blur: -1}", "{blur: 100001}", "{blur: 4}", "{noise: .nan}",
                             "{noise: -2}", "{noise: 256}"}) {
    const auto path = Write("robot.yaml", std::string("robot_id: r1\nsession: s\nvirtual: true\n"
                                                      "render: ") +
                                              render + "\n");
    const auto c = LoadDaemonConfig(path.string());
    ASSERT_TRUE(c.ok()) << render << ": " << c.status();
    const absl::Status s = CheckDaemonConfig(*c);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << render;
    EXPECT_NE(s.message().find("render."), std::string::npos) << s;
  }
}

}  // namespace
}  // namespace oldex::robotd
