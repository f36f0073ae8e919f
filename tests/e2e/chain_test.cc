// The imitation game end to end, as a user runs it: the real oldex-server, two real
// oldex-robotd processes with virtual bodies (RCB-1 emulators on ptys, virtual cameras), and
// oldexctl.  A short chain (8 repetitions, 3 behaviours, r2 loses its elbow at repetition 4):
// the configuration event comes at iteration 4, each configuration has its contexts, the trees
// come out of oldexctl, classification picks each configuration's context, and a robot killed
// mid-chain pauses it until it is back.
#include <gtest/gtest.h>

#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "tests/testing/run_command.h"
#include "tests/testing/server_process.h"

namespace oldex {
namespace {

using nlohmann::json;

class Chain : public testing::ScratchDir {
 protected:
  void SetUp() override {
    ScratchDir::SetUp();
    server_ = std::make_unique<testing::ServerProcess>(
        OLDEX_SERVER, std::vector<std::string>{"--data-dir", (dir_ / "var").string()});
    ASSERT_TRUE(server_->started()) << server_->log();
    ASSERT_EQ(Ctl("create game").exit_code, 0);
    for (const char* r : {"r1", "r2"}) robots_[r] = Robot(r);
  }
  std::unique_ptr<testing::ChildProcess> Robot(const std::string& id) {
    auto p = std::make_unique<testing::ChildProcess>(
        std::vector<std::string>{ROBOTD, "run", "--virtual", "--robot-id", id, "--session", "game",
                                 "--server", server_->address(), "--time-scale", "25"},
        "running as ");
    EXPECT_TRUE(p->started()) << p->log();
    return p;
  }
  testing::CommandResult Ctl(const std::string& args) {
    return testing::RunCommand(std::string(OLDEXCTL) + " " + args + " --server " +
                               server_->address() + " 2>&1");
  }
  json CtlJson(const std::string& args) {
    const auto r = Ctl(args + " -o json");
    EXPECT_EQ(r.exit_code, 0) << r.out;
    return json::parse(r.out, nullptr, false);
  }
  // WaitChain polls the chain's status until `done` says so (or 60 s pass).
  template <typename Done>
  json WaitChain(Done done) {
    json c;
    for (int i = 0; i < 600; ++i) {
      c = CtlJson("chain status game");
      if (done(c)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return c;
  }
  void WaitRobots(std::size_t n) {
    for (int i = 0; i < 100; ++i) {
      if (CtlJson("robots")["robots"].size() == n) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    FAIL() << "robots did not connect";
  }

  void TearDown() override {
    if (HasFailure()) {  // what the processes said, to see why
      std::cerr << "--- oldex-server log\n" << server_->log();
      for (const auto& [id, p] : robots_) std::cerr << "--- " << id << " log\n" << p->log();
    }
    ScratchDir::TearDown();
  }

  std::unique_ptr<testing::ServerProcess> server_;
  std::map<std::string, std::unique_ptr<testing::ChildProcess>> robots_;
};

TEST_F(Chain, TwoVirtualRobotsPlayTheGameAndOldexSeesTheElbowGo) {
  WaitRobots(2);
  auto started =
      Ctl("chain start game --robots r1,r2 --repetitions 8 --behaviors waving,cheer,exercise "
          "--damage r2:theta3@4");
  ASSERT_EQ(started.exit_code, 0) << started.out;
  // Kill r2 (-9) once two repetitions are done: the chain pauses, naming it.
  WaitChain([](const json& c) { return c.value("done", json::array()).size() >= 2; });
  robots_["r2"]->Kill(SIGKILL);
  json paused = WaitChain([](const json& c) { return c["state"] == "CHAIN_STATE_PAUSED"; });
  ASSERT_EQ(paused["state"], "CHAIN_STATE_PAUSED") << paused.dump();
  EXPECT_NE(paused["message"].get<std::string>().find("robot r2 is offline"), std::string::npos);
  robots_["r2"] = Robot("r2");  // back: the chain resumes
  json done = WaitChain([](const json& c) {
    return c["state"] != "CHAIN_STATE_RUNNING" && c["state"] != "CHAIN_STATE_PAUSED";
  });
  ASSERT_EQ(done["state"], "CHAIN_STATE_DONE") << done.dump();
  ASSERT_EQ(done["done"].size(), 8u);
  // The error of the game grows: the last repetition is further from the catalog than the
  // first, and from repetition 4 on the observations have no elbow.
  EXPECT_GT(done["done"][7]["mean_abs_error_deg"].get<double>(),
            done["done"][0]["mean_abs_error_deg"].get<double>());
  EXPECT_EQ(done["done"][3]["joint_names"], json::array({"theta2"}));
  EXPECT_EQ(done["done"][2]["joint_names"], json::array({"theta2", "theta3"}));

  // The configuration event at iteration 4 (the session started with this chain).
  const auto events = Ctl("events game -o json");
  ASSERT_EQ(events.exit_code, 0) << events.out;
  int configuration_at = -1;
  std::istringstream lines(events.out);
  for (std::string line; std::getline(lines, line);) {
    const json e = json::parse(line)["context"];
    if (e["kind"] == "EVENT_KIND_CONFIGURATION") {
      configuration_at = e["iteration"];
      EXPECT_EQ(e["removed_attributes"].size(), 15u);
    }
  }
  EXPECT_EQ(configuration_at, 4);

  // At least one context per configuration, each with a tree oldexctl can draw.
  const json contexts = CtlJson("contexts game")["contexts"];
  std::map<std::string, int> last_of;  // configuration -> its latest context
  for (const json& c : contexts) {
    std::string conf;
    for (const auto& j : c["configuration"]) conf += j.get<std::string>() + ",";
    last_of[conf] = c.value("id", 0);
    const auto dot = Ctl("tree game " + std::to_string(c.value("id", 0)) + " --format dot");
    ASSERT_EQ(dot.exit_code, 0) << dot.out;
    EXPECT_NE(dot.out.find("digraph"), std::string::npos);
  }
  ASSERT_EQ(last_of.size(), 2u) << contexts.dump();
  ASSERT_TRUE(last_of.count("theta2,theta3,"));
  ASSERT_TRUE(last_of.count("theta2,"));

  // Classification on each configuration uses that configuration's context.
  ASSERT_EQ(testing::RunCommand(std::string(OLDEXCTL) +
                                " simulate --repetitions 1 --instances 1 "
                                "--behaviors waving,cheer,exercise --out " +
                                (dir_ / "fresh.csv").string())
                .exit_code,
            0);
  {  // the same sequences without the elbow: the first 19 columns (4 + theta2_01..theta2_15)
    std::istringstream fresh(testing::ReadFile(dir_ / "fresh.csv"));
    std::string no_elbow;
    for (std::string line; std::getline(fresh, line);) {
      std::size_t end = 0;
      for (int commas = 0; end < line.size() && !(line[end] == ',' && ++commas == 19);) ++end;
      no_elbow += line.substr(0, end) + "\n";
    }
    ASSERT_NE(no_elbow.find("theta2_15"), std::string::npos) << no_elbow.substr(0, 300);
    ASSERT_EQ(no_elbow.find("theta3"), std::string::npos) << no_elbow.substr(0, 300);
    Write("no-elbow.csv", no_elbow);
  }
  for (auto [file, conf] :
       {std::pair{"fresh.csv", "theta2,theta3,"}, std::pair{"no-elbow.csv", "theta2,"}}) {
    const auto r = Ctl("classify game " + (dir_ / file).string() + " -o json");
    ASSERT_EQ(r.exit_code, 0) << r.out;
    std::istringstream rows(r.out);
    int n = 0;
    for (std::string line; std::getline(rows, line); ++n) {
      EXPECT_EQ(json::parse(line)["result"].value("context", 0), last_of[conf]) << line;
    }
    EXPECT_EQ(n, 3);
  }
  EXPECT_EQ(Ctl("chain status nope").exit_code, 1);
}

// A robot's serial line that goes away (its board emulator killed -9: the pty closes under the
// driver) is reported as the robot's state; the daemon lives on, and when the line returns at
// the same path it reconnects by itself and performs again.
TEST_F(Chain, ARobotWhoseSerialLineDropsReportsItAndRecoversWhenItReturns) {
  const std::string line = (dir_ / "khr1-line").string();
  auto emulator = [&] {
    auto e = std::make_unique<testing::ChildProcess>(
        std::vector<std::string>{ROBOTD, "emulate-rcb1", "--link", line}, "/dev/");
    EXPECT_TRUE(e->started()) << e->log();
    return e;
  };
  auto boards = emulator();
  robots_["r3"] = std::make_unique<testing::ChildProcess>(
      std::vector<std::string>{ROBOTD, "run", "--virtual", "--serial", line, "--robot-id", "r3",
                               "--session", "game", "--server", server_->address(), "--time-scale",
                               "25"},
      "running as ");
  ASSERT_TRUE(robots_["r3"]->started()) << robots_["r3"]->log();
  auto state_of_r3 = [&](const std::string& want) {
    std::string state;
    for (int i = 0; i < 100; ++i) {
      const json all = CtlJson("robots");  // kept: the loop below refers into it
      for (const json& r : all["robots"]) {
        if (r["robot_id"] == "r3") state = r.value("state", "");
      }
      if (state.find(want) != std::string::npos) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return state;
  };
  EXPECT_EQ(state_of_r3("ready"), "ready");
  boards->Kill(SIGKILL);
  const std::string lost = state_of_r3("is down");
  EXPECT_NE(lost.find("serial line " + line + " is down"), std::string::npos) << lost;
  // A command meanwhile fails, saying why, and the daemon is still there.
  ASSERT_EQ(Ctl("chain start game --robots r3 --behaviors waving --repetitions 1").exit_code, 0);
  json failed = WaitChain([](const json& c) {
    return c["state"] != "CHAIN_STATE_RUNNING" && c["state"] != "CHAIN_STATE_PAUSED";
  });
  EXPECT_EQ(failed["state"], "CHAIN_STATE_FAILED") << failed.dump();
  EXPECT_NE(failed["message"].get<std::string>().find("is down"), std::string::npos)
      << failed.dump();
  boards = emulator();  // the port returns
  EXPECT_EQ(state_of_r3("ready"), "ready");
  ASSERT_EQ(Ctl("chain start game --robots r3 --behaviors waving --repetitions 1").exit_code, 0);
  json done = WaitChain([](const json& c) {
    return c["state"] != "CHAIN_STATE_RUNNING" && c["state"] != "CHAIN_STATE_PAUSED";
  });
  EXPECT_EQ(done["state"], "CHAIN_STATE_DONE") << done.dump();
}

// A real (not virtual) robot whose camera gives only unreadable frames and then ends: each
// observation fails saying so, the chain stops with that reason, and the daemon stays up for
// the next command.
TEST_F(Chain, ARobotWhoseCameraGivesNoFramesSaysSoAndStaysUp) {
  const std::string line = (dir_ / "khr1-line").string();
  testing::ChildProcess boards({ROBOTD, "emulate-rcb1", "--link", line}, "/dev/");
  ASSERT_TRUE(boards.started()) << boards.log();
  for (const char* f : {"cam00.png", "cam01.png"}) Write(f, "not a PNG at all");
  robots_["r4"] = std::make_unique<testing::ChildProcess>(
      std::vector<std::string>{ROBOTD, "run", "--serial", line, "--camera",
                               (dir_ / "cam%02d.png").string(), "--robot-id", "r4", "--session",
                               "game", "--server", server_->address()},
      "running as ");
  ASSERT_TRUE(robots_["r4"]->started()) << robots_["r4"]->log();
  WaitRobots(3);
  for (int attempt = 0; attempt < 2; ++attempt) {
    ASSERT_EQ(
        Ctl("chain start game --robots r4 --behaviors waving --repetitions 1 --fps 30").exit_code,
        0);
    json failed = WaitChain([](const json& c) {
      return c["state"] != "CHAIN_STATE_RUNNING" && c["state"] != "CHAIN_STATE_PAUSED";
    });
    EXPECT_EQ(failed["state"], "CHAIN_STATE_FAILED") << failed.dump();
    EXPECT_NE(failed["message"].get<std::string>().find("gives no frames"), std::string::npos)
        << failed.dump();
  }
  EXPECT_NE(robots_["r4"]->log().find("unreadable image, skipped"), std::string::npos);
  WaitRobots(3);  // still connected
}

// The server killed -9 in the middle of a chain: started again at the same address, it resumes
// the chain where the log says it was; the robots reconnect and re-send what was not
// acknowledged; every behaviour of every repetition is observed and trained exactly once.
TEST_F(Chain, ResumesAfterTheServerIsKilledMidChainWithNothingLostOrTrainedTwice) {
  WaitRobots(2);
  ASSERT_EQ(Ctl("chain start game --robots r1,r2 --repetitions 6 --behaviors waving,cheer,exercise")
                .exit_code,
            0);
  WaitChain([](const json& c) {
    return c.value("done", json::array()).size() >= 2 && c.value("behavior", "") == "cheer";
  });
  const std::string address = server_->address();
  server_->Kill(SIGKILL);
  server_ = std::make_unique<testing::ServerProcess>(
      OLDEX_SERVER, std::vector<std::string>{"--data-dir", (dir_ / "var").string()},
      std::chrono::seconds(30), address);
  ASSERT_TRUE(server_->started()) << server_->log();
  json done = WaitChain([](const json& c) {
    return c["state"] != "CHAIN_STATE_RUNNING" && c["state"] != "CHAIN_STATE_PAUSED";
  });
  ASSERT_EQ(done["state"], "CHAIN_STATE_DONE") << done.dump();
  ASSERT_EQ(done["done"].size(), 6u) << done.dump();
  for (int r = 0; r < 6; ++r) EXPECT_EQ(done["done"][r]["repetition"], r + 1);
  EXPECT_NE(server_->log().find("resumed at repetition"), std::string::npos) << server_->log();
  const json session = CtlJson("session game");
  EXPECT_EQ(session["iterations_ended"], 6) << session.dump();
  EXPECT_EQ(session["sequences"], "18") << session.dump();  // 6 repetitions x 3 behaviours
}

// A robot the server refuses for good (no such session) stops and says why, instead of
// retrying forever; an id the server would refuse is refused before it dials.  `timeout` bounds
// the wait should the daemon retry after all (124 is timeout's own exit code).
TEST_F(Chain, ARobotRefusedForGoodExitsSayingWhyInsteadOfRetrying) {
  const std::string run = std::string("timeout 60 ") + ROBOTD + " run --virtual --server " +
                          server_->address() + " --time-scale 25 ";
  auto r = testing::RunCommand(run + "--robot-id r9 --session nosuch 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("refused this robot (NOT_FOUND): no session named 'nosuch'"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("retrying"), std::string::npos) << r.out;
  r = testing::RunCommand(run + "--robot-id 'r 1' --session game 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("robot id 'r 1' has a character outside [A-Za-z0-9_.-]"), std::string::npos)
      << r.out;
  // A server that is not there is retried (until `timeout` stops it), its failures logged by
  // code name; a serial line that cannot be opened is 3, as the table every --help prints says.
  r = testing::RunCommand(std::string("timeout 3 ") + ROBOTD +
                          " run --virtual --robot-id r9 --session game --server 127.0.0.1:1 2>&1");
  EXPECT_EQ(r.exit_code, 124) << r.out;
  EXPECT_NE(r.out.find("not connected (UNAVAILABLE: "), std::string::npos) << r.out;
  r = testing::RunCommand(
      std::string("timeout 20 ") + ROBOTD + " run --robot-id r9 --session game --serial " +
      (dir_ / "no-such-tty").string() + " --camera 0 --server " + server_->address() + " 2>&1");
  EXPECT_EQ(r.exit_code, 3) << r.out;
  for (const char* help : {" --help", " run --help"}) {
    r = testing::RunCommand(std::string(ROBOTD) + help);
    EXPECT_EQ(r.exit_code, 0) << help;
    EXPECT_NE(r.out.find("Exit codes: 0 done; 1 refused"), std::string::npos) << help << r.out;
  }
}

// A chain starts only with robots that are here, on this session, and damage names joints they
// have: otherwise StartChain says which and nothing waits.
TEST_F(Chain, StartRefusesRobotsThatAreAbsentOrElsewhereAndJointsTheyLack) {
  WaitRobots(2);
  auto r = Ctl("chain start game --robots r1,r7");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("robot 'r7' is not connected (connected to session 'game': r1, r2)"),
            std::string::npos)
      << r.out;
  ASSERT_EQ(Ctl("create other").exit_code, 0);
  robots_["r5"] = std::make_unique<testing::ChildProcess>(
      std::vector<std::string>{ROBOTD, "run", "--virtual", "--robot-id", "r5", "--session", "other",
                               "--server", server_->address(), "--time-scale", "25"},
      "running as ");
  ASSERT_TRUE(robots_["r5"]->started()) << robots_["r5"]->log();
  WaitRobots(3);
  r = Ctl("chain start game --robots r1,r5");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("robot 'r5' is connected to session 'other', not 'game'"), std::string::npos)
      << r.out;
  r = Ctl("chain start game --robots r1,r2 --damage r2:elbow@1");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("damage[0]: robot 'r2' has no joint 'elbow' (its joints: theta2, theta3)"),
            std::string::npos)
      << r.out;
  // Nothing started, nothing damaged.
  EXPECT_EQ(Ctl("chain status game").exit_code, 1);
  const json robots = CtlJson("robots");  // kept: the loop refers into it
  ASSERT_EQ(robots["robots"].size(), 3u) << robots.dump();
  for (const json& robot : robots["robots"]) {
    EXPECT_EQ(robot["state"], "ready") << robot.dump();
  }
  // One that starts runs alone, and can be stopped.
  ASSERT_EQ(Ctl("chain start game --robots r1,r2 --repetitions 50").exit_code, 0);
  r = Ctl("chain start game --robots r1,r2");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("a chain is already running on session 'game'"), std::string::npos) << r.out;
  r = Ctl("chain stop game");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("chain on game: stopped"), std::string::npos) << r.out;
}

// A robot offline for longer than --offline-timeout fails the chain, naming it: no chain waits
// forever for a robot that does not come back.
TEST_F(Chain, ARobotOfflineTooLongFailsTheChainInsteadOfPausingItForever) {
  WaitRobots(2);
  ASSERT_EQ(Ctl("chain start game --robots r1,r2 --repetitions 20 --offline-timeout 2").exit_code,
            0);
  WaitChain([](const json& c) { return c.value("done", json::array()).size() >= 1; });
  robots_["r2"]->Kill(SIGKILL);
  const json failed = WaitChain([](const json& c) { return c["state"] == "CHAIN_STATE_FAILED"; });
  EXPECT_EQ(failed["state"], "CHAIN_STATE_FAILED") << failed.dump();
  EXPECT_NE(failed["message"].get<std::string>().find("robot r2 was offline for 2 s"),
            std::string::npos)
      << failed.dump();
}

// Damage lasts until repaired, across chains; --repair restores it.  The latest chain is still
// there for `chain status` after the server restarts.
TEST_F(Chain, DamageLastsAcrossChainsUntilRepairedAndTheLastChainOutlivesARestart) {
  WaitRobots(2);
  // Repetition 1: r1 teaches r2; repetition 2: r2 teaches r1.
  auto play = [&](const std::string& extra) {
    const auto started =
        Ctl("chain start game --robots r1,r2 --repetitions 2 --behaviors waving " + extra);
    EXPECT_EQ(started.exit_code, 0) << started.out;
    return WaitChain([](const json& c) {
      return c["state"] != "CHAIN_STATE_RUNNING" && c["state"] != "CHAIN_STATE_PAUSED";
    });
  };
  auto state_of = [&](const std::string& id) {
    const json robots = CtlJson("robots");  // kept: the loop refers into it
    for (const json& robot : robots["robots"]) {
      if (robot["robot_id"] == id) return robot.value("state", "");
    }
    return std::string("offline");
  };
  json first = play("--damage r2:theta3@1");
  ASSERT_EQ(first["state"], "CHAIN_STATE_DONE") << first.dump();
  EXPECT_EQ(first["done"][0]["joint_names"], json::array({"theta2"}));  // r2 observed
  EXPECT_EQ(state_of("r2"), "damaged: lost theta3");

  json second = play("");
  ASSERT_EQ(second["state"], "CHAIN_STATE_DONE") << second.dump();
  EXPECT_EQ(second["done"][0]["joint_names"], json::array({"theta2"})) << "the damage carries over";

  json third = play("--repair");
  ASSERT_EQ(third["state"], "CHAIN_STATE_DONE") << third.dump();
  EXPECT_EQ(third["done"][0]["joint_names"], json::array({"theta2", "theta3"}));
  EXPECT_EQ(state_of("r2"), "ready");

  const std::string address = server_->address();
  EXPECT_EQ(server_->Stop(), 0);
  server_ = std::make_unique<testing::ServerProcess>(
      OLDEX_SERVER, std::vector<std::string>{"--data-dir", (dir_ / "var").string()},
      std::chrono::seconds(30), address);
  ASSERT_TRUE(server_->started()) << server_->log();
  const json after = CtlJson("chain status game");
  EXPECT_EQ(after["state"], "CHAIN_STATE_DONE") << after.dump();
  EXPECT_EQ(after["spec"]["repair"], true) << after.dump();
  EXPECT_EQ(after["done"], third["done"]);
}

}  // namespace
}  // namespace oldex
