// oldexctl's server subcommands against the real oldex-server: tables, -o json, exit codes.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "nlohmann/json.hpp"
#include "oldex/v1/learner.grpc.pb.h"
#include "tests/testing/paper_requests.h"
#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"

namespace oldex {
namespace {

class OldexctlServer : public testing::ScratchDir {
 protected:
  void SetUp() override {
    ScratchDir::SetUp();
    server_ = std::make_unique<testing::ServerProcess>(
        OLDEX_SERVER, std::vector<std::string>{"--data-dir", (dir_ / "data").string()});
    ASSERT_TRUE(server_->started()) << server_->log();
    auto learner = v1::Learner::NewStub(
        grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name("arm");
    v1::Session s;
    ASSERT_TRUE(learner->CreateSession(&ctx, req, &s).ok());
    // Both robots lose the elbow at repetition 6: a configuration context at iteration 7.
    for (const auto& r : testing::PaperIterations("arm", {.seed = 3,
                                                         .repetitions = 10,
                                                         .break_at = 6,
                                                         .broken = behavior::Broken::kBoth,
                                                         .behaviors = {"waving", "cheer"}})) {
      grpc::ClientContext c;
      v1::TrainResponse resp;
      ASSERT_TRUE(learner->Train(&c, r, &resp).ok());
    }
  }
  testing::CommandResult Run(const std::string& args) {
    return testing::RunCommand(std::string(OLDEXCTL) + " " + args + " --server " +
                               server_->address() + " 2>&1");
  }
  std::unique_ptr<testing::ServerProcess> server_;
};

TEST_F(OldexctlServer, SessionsAndContextsAsTablesAndJson) {
  auto r = Run("sessions");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("arm"), std::string::npos) << r.out;
  r = Run("sessions -o json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto sessions = nlohmann::json::parse(r.out);
  EXPECT_EQ(sessions["sessions"][0]["name"], "arm");
  EXPECT_EQ(sessions["sessions"][0]["iterations_ended"], 10);
  r = Run("contexts arm -o json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto contexts = nlohmann::json::parse(r.out)["contexts"];
  bool elbowless = false;
  for (const auto& c : contexts) {
    if (c["configuration"] == nlohmann::json({"theta2"})) {
      elbowless = true;
      EXPECT_EQ(c["reason"], "EVENT_KIND_CONFIGURATION");
      EXPECT_EQ(c["spans"][0]["first_iteration"], 7);
    }
  }
  EXPECT_TRUE(elbowless) << r.out;
  r = Run("contexts arm");
  EXPECT_NE(r.out.find("configuration  "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(current)"), std::string::npos) << r.out;
}

TEST_F(OldexctlServer, TreesDiffsAndEvents) {
  auto r = Run("tree arm 0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("theta"), std::string::npos) << r.out;
  r = Run("tree arm --format dot");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out.rfind("digraph", 0), 0u) << r.out;
  r = Run("tree arm 0 --format json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["nodes"].empty());
  r = Run("events arm -o json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::istringstream lines(r.out);
  std::vector<nlohmann::json> events;
  for (std::string line; std::getline(lines, line);) {
    events.push_back(nlohmann::json::parse(line)["context"]);  // SessionEvent.context
  }
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events[0]["kind"], "EVENT_KIND_START");
  int configuration_at = -1;
  int to = -1;
  for (const auto& e : events) {
    if (e["kind"] == "EVENT_KIND_CONFIGURATION") {
      configuration_at = e["iteration"];
      to = e["to_context"];
    }
  }
  EXPECT_EQ(configuration_at, 7);
  r = Run("diff arm 0 " + std::to_string(to));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("only in 0:"), std::string::npos) << r.out;
}

TEST_F(OldexctlServer, ExportImportDeleteAndErrors) {
  const std::string file = (dir_ / "arm.bin").string();
  auto r = Run("export arm " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  r = Run("import " + file + " --as copy");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("imported copy: 10 iterations"), std::string::npos) << r.out;
  EXPECT_EQ(Run("tree copy 0").out, Run("tree arm 0").out);
  r = Run("delete copy");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  r = Run("session copy");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("no session named 'copy'"), std::string::npos) << r.out;
  r = Run("tree arm 99");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("no context 99"), std::string::npos) << r.out;
  r = Run("import " + Write("junk.bin", "not an export").string());
  EXPECT_EQ(r.exit_code, 1);
  r = testing::RunCommand(std::string(OLDEXCTL) + " sessions --server 127.0.0.1:1 2>&1");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("cannot reach oldex-server at 127.0.0.1:1"), std::string::npos) << r.out;
  r = Run("contexts");
  EXPECT_EQ(r.exit_code, 2) << r.out;  // SESSION is required
}

}  // namespace
}  // namespace oldex
