// oldexctl's server subcommands against the real oldex-server: tables, -o json, exit codes.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <iterator>
#include <set>
#include <thread>
#include <tuple>

#include "nlohmann/json.hpp"
#include "oldex/v1/learner.grpc.pb.h"
#include "tests/testing/channel.h"
#include "tests/testing/paper_requests.h"
#include "tests/testing/run_command.h"
#include "tests/testing/scratch_dir.h"
#include "tests/testing/server_process.h"
#include "tests/testing/wait.h"

namespace oldex {
namespace {

class OldexctlServer : public testing::ScratchDir {
 protected:
  void SetUp() override {
    ScratchDir::SetUp();
    server_ = std::make_unique<testing::ServerProcess>(
        OLDEX_SERVER, std::vector<std::string>{"--data-dir", (dir_ / "data").string()});
    ASSERT_TRUE(server_->started()) << server_->log();
    ASSERT_NO_FATAL_FAILURE(Train("arm", {"waving", "cheer"}));
  }
  // Train makes session `name` and trains it with `behaviors` over 10 repetitions; both robots
  // lose the elbow at repetition 6: a configuration context at iteration 7.
  void Train(const std::string& name, const std::vector<std::string>& behaviors,
             v1::Rule rule = v1::RULE_UNSPECIFIED) {
    auto learner = v1::Learner::NewStub(testing::TestChannel(server_->address()));
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name(name);
    req.mutable_config()->mutable_oldex()->set_rule(rule);
    v1::Session s;
    ASSERT_TRUE(learner->CreateSession(&ctx, req, &s).ok());
    for (const auto& r : testing::PaperIterations(name, {.seed = 3,
                                                        .repetitions = 10,
                                                        .break_at = 6,
                                                        .broken = experiments::Broken::kBoth,
                                                        .behaviors = behaviors})) {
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
  EXPECT_NE(r.out.find("TOLERANCE"), std::string::npos) << r.out;
}

// --best-context asks the server for the context of the sequence's configuration whose tree is
// most confident; the answer lists every candidate, best first, and says why.  Under the paper's
// rule the nine behaviours drift into several contexts of one configuration.
TEST_F(OldexctlServer, BestContextChoosesTheMostConfidentContextAndSaysWhy) {
  ASSERT_NO_FATAL_FAILURE(Train("nine", {}, v1::RULE_PAPER));
  const std::string csv = (dir_ / "fresh9.csv").string();
  ASSERT_EQ(testing::RunCommand(std::string(OLDEXCTL) +
                                " simulate --repetitions 1 --instances 1 --out " + csv)
                .exit_code,
            0);
  const auto r = Run("classify nine " + csv + " --best-context -o json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::istringstream rows(r.out);
  int n = 0;
  for (std::string line; std::getline(rows, line); ++n) {
    const auto result = nlohmann::json::parse(line)["result"];
    const auto& candidates = result["candidates"];
    ASSERT_GE(candidates.size(), 2u) << line;
    for (std::size_t i = 1; i < candidates.size(); ++i) {
      EXPECT_GE(candidates[i - 1]["confidence"].get<double>(),
                candidates[i]["confidence"].get<double>())
          << line;
    }
    EXPECT_EQ(result.value("context", 0), candidates[0].value("context", 0)) << line;
    EXPECT_EQ(result["label"], candidates[0]["label"]) << line;
    EXPECT_NE(result["reason"].get<std::string>().find("is the most confident"), std::string::npos)
        << line;
  }
  EXPECT_EQ(n, 9);
  const auto both = Run("classify nine " + csv + " --best-context --context 0");
  EXPECT_EQ(both.exit_code, 2) << both.out;
  EXPECT_NE(both.out.find("excludes"), std::string::npos) << both.out;
}

// Under the evidence rule `events` says, in words, why a drift was declared and why a stored
// context was taken back: here waving and cheer swap labels for three repetitions and then
// swap back.
TEST_F(OldexctlServer, EventsSayWhyTheEvidenceRuleDeclaredADrift) {
  auto learner = v1::Learner::NewStub(testing::TestChannel(server_->address()));
  {
    grpc::ClientContext ctx;
    v1::CreateSessionRequest req;
    req.set_name("swap");
    v1::Session s;
    ASSERT_TRUE(learner->CreateSession(&ctx, req, &s).ok());
  }
  auto requests = testing::PaperIterations(
      "swap", {.seed = 5, .repetitions = 14, .behaviors = {"waving", "cheer"}});
  for (std::size_t i = 6; i < 9; ++i) {
    for (v1::JointSequence& q : *requests[i].mutable_sequences()) {
      q.set_label(q.label() == "waving" ? "cheer" : "waving");
    }
  }
  for (const auto& r : requests) {
    grpc::ClientContext c;
    v1::TrainResponse resp;
    ASSERT_TRUE(learner->Train(&c, r, &resp).ok());
  }
  const auto r = Run("events swap");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("drift         context 0 -> 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the model's error rose from"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("recurrence    context 1 -> 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("context 0 fits this iteration"), std::string::npos) << r.out;
  const auto contexts = Run("contexts swap");
  EXPECT_NE(contexts.out.find("%"), std::string::npos) << contexts.out;  // error and tolerance
}

// The rule is chosen at creation and shown by `session`; a confidence outside (0.5, 1) is
// refused by the server, naming the field.
TEST_F(OldexctlServer, CreateChoosesTheRuleAndTheServerChecksTheConfidence) {
  auto r = Run("create by-paper --rule paper");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  r = Run("session by-paper -o json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(r.out)["config"]["oldex"]["rule"], "RULE_PAPER") << r.out;
  r = Run("create by-evidence --confidence 0.999");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  r = Run("session by-evidence");
  EXPECT_NE(r.out.find("rule evidence (confidence 0.999, 8 models per configuration)"),
            std::string::npos)
      << r.out;
  r = Run("create sure --confidence 1.5");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("config.oldex.confidence is 1.5; it must be in (0.5, 1)"), std::string::npos)
      << r.out;
}

TEST_F(OldexctlServer, TreesDiffsAndEvents) {
  auto r = Run("tree arm 0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // The text is the JSON tree's root test, then its subtrees.
  const auto json_tree = nlohmann::json::parse(Run("tree arm 0 --format json").out);
  const std::string root = json_tree["nodes"][0]["test"]["attribute"];
  ASSERT_FALSE(root.empty()) << json_tree.dump();
  EXPECT_EQ(r.out.find("\n" + root + " < "), r.out.find('\n')) << r.out;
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
  for (const auto& e : events) {
    if (e["kind"] == "EVENT_KIND_CONFIGURATION") configuration_at = e["iteration"];
  }
  EXPECT_EQ(configuration_at, 7);
  // The diff against the trees themselves: the attributes each one tests, read off its nodes.
  // In "arm" both contexts test theta2 only; in "limbs", weights and curl_mid differ in the
  // elbow alone, so its context 0 tests theta3 and its elbowless context cannot.
  ASSERT_NO_FATAL_FAILURE(Train("limbs", {"waving", "cheer", "weights", "curl_mid"}));
  int limbs_to = -1;
  {
    std::istringstream limbs_events(Run("events limbs -o json").out);
    for (std::string line; std::getline(limbs_events, line);) {
      const auto e = nlohmann::json::parse(line)["context"];
      if (e["kind"] == "EVENT_KIND_CONFIGURATION") limbs_to = e["to_context"];
    }
  }
  ASSERT_GT(limbs_to, 0);
  auto tested = [&](int context) {
    const auto tree =
        nlohmann::json::parse(Run("tree limbs " + std::to_string(context) + " --format json").out);
    std::set<std::string> names;
    for (const auto& node : tree["nodes"]) {
      if (node.contains("test") && !node["test"]["attribute"].get<std::string>().empty()) {
        names.insert(node["test"]["attribute"].get<std::string>());
      }
    }
    return names;
  };
  const std::set<std::string> a = tested(0), b = tested(limbs_to);
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  std::vector<std::string> only_a, only_b, both;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only_a));
  std::set_difference(b.begin(), b.end(), a.begin(), a.end(), std::back_inserter(only_b));
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(both));
  ASSERT_FALSE(only_a.empty() && only_b.empty()) << "the two trees test the same attributes";
  // Both ways round, so that each of only_in_a and only_in_b is checked on a non-empty set.
  for (const auto& [first, second, only_first, only_second] :
       {std::tuple{0, limbs_to, only_a, only_b}, std::tuple{limbs_to, 0, only_b, only_a}}) {
    r = Run("diff limbs " + std::to_string(first) + " " + std::to_string(second) + " -o json");
    ASSERT_EQ(r.exit_code, 0) << r.out;
    const auto diff = nlohmann::json::parse(r.out);
    EXPECT_EQ(diff["only_in_a"], nlohmann::json(only_first)) << r.out;
    EXPECT_EQ(diff["only_in_b"], nlohmann::json(only_second)) << r.out;
    EXPECT_EQ(diff["in_both"], nlohmann::json(both)) << r.out;
  }
  r = Run("diff limbs 0 " + std::to_string(limbs_to));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto list = [](const std::vector<std::string>& v) {
    std::string out;
    for (const auto& x : v) out += (out.empty() ? "" : ", ") + x;
    return out.empty() ? std::string("none") : out;
  };
  EXPECT_NE(r.out.find("only in 0: " + list(only_a) + "\n"), std::string::npos) << r.out;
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
  EXPECT_EQ(r.exit_code, 2);  // unreadable input
  EXPECT_NE(r.out.find("junk.bin is not an oldex session export"), std::string::npos) << r.out;
  r = testing::RunCommand(std::string(OLDEXCTL) + " sessions --server 127.0.0.1:1 2>&1");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("cannot reach oldex-server at 127.0.0.1:1"), std::string::npos) << r.out;
  r = Run("contexts");
  EXPECT_EQ(r.exit_code, 2) << r.out;  // SESSION is required
}

TEST_F(OldexctlServer, CreateAndClassifyFromCsvAndJson) {
  auto r = Run("create fixed --joints theta2,theta3 --frames 15");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("created fixed: 15 frames per sequence, joints theta2,theta3"),
            std::string::npos)
      << r.out;
  r = Run("create fixed");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("already"), std::string::npos) << r.out;

  // `arm` learned waving and cheer; fresh performances of them, as simulate writes them.
  const std::string csv = (dir_ / "fresh.csv").string();
  ASSERT_EQ(testing::RunCommand(std::string(OLDEXCTL) +
                                " simulate --repetitions 1 --instances 2 --behaviors waving,cheer "
                                "--out " +
                                csv)
                .exit_code,
            0);
  r = Run("classify arm " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("SEQUENCE"), std::string::npos) << r.out;
  // The count is the JSON's own: the labels that equal the expected ones.
  const auto json_rows = Run("classify arm " + csv + " -o json");
  ASSERT_EQ(json_rows.exit_code, 0) << json_rows.out;
  int right = 0, rows_seen = 0;
  std::istringstream each(json_rows.out);
  for (std::string line; std::getline(each, line); ++rows_seen) {
    const auto j = nlohmann::json::parse(line);
    right += j["result"]["label"] == j["expected"];
  }
  ASSERT_EQ(rows_seen, 4) << json_rows.out;
  EXPECT_GE(right, 3) << "waving and cheer are far apart: " << json_rows.out;
  EXPECT_NE(r.out.find("\n" + std::to_string(right) + " of 4 as expected"), std::string::npos)
      << r.out;
  r = Run("classify arm " + csv + " -o json --context 0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::istringstream rows(r.out);
  int n = 0;
  for (std::string line; std::getline(rows, line); ++n) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["result"].value("context", -1), 0) << line;
    EXPECT_TRUE(j["expected"] == "waving" || j["expected"] == "cheer") << line;
    EXPECT_FALSE(j["result"]["path"].empty()) << line;
  }
  EXPECT_EQ(n, 4);
  // One JointSequence as JSON.
  const auto one = Write(
      "one.json", R"({"joint_names": ["theta2"], "frames": [)" + [] {
        std::string f;
        for (int i = 0; i < 15; ++i) f += std::string(i ? "," : "") + R"({"positions_deg": [40]})";
        return f;
      }() + "]}");
  r = Run("classify arm " + one.string());
  EXPECT_EQ(r.exit_code, 0) << r.out;
  // Errors: a file without joint columns (usage, 2); a sequence of the wrong length (refused, 1,
  // naming the file's line).
  r = Run("classify arm " + Write("bad.csv", "a,b\n1,2\n").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("no <joint>_<NN> columns"), std::string::npos) << r.out;
  r = Run("classify arm " + Write("short.csv", "theta2_01,theta2_02\n1,2\n").string());
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("short.csv:2: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 frames; the session expects 15"), std::string::npos) << r.out;
}

TEST_F(OldexctlServer, RobotsAndChainCommands) {
  auto r = Run("robots");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("ROBOT"), std::string::npos) << r.out;
  r = Run("robots -o json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(nlohmann::json::parse(r.out).is_object()) << r.out;
  r = Run("chain status arm");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("no chain has run on session 'arm'"), std::string::npos) << r.out;
  r = Run("chain start arm --robots r1 --behaviors dance");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("'dance' is not in the catalog"), std::string::npos) << r.out;
  r = Run("chain start arm --robots r1 --damage r1-theta3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("ROBOT:JOINT@REPETITION"), std::string::npos) << r.out;
  r = Run("chain start arm --robots r1 --damage r9:theta3@2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("robot 'r9' is not in the chain"), std::string::npos) << r.out;
  // A chain needs its robots connected to the session now (none is here).
  r = Run("chain start arm --robots r1 --repetitions 2");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("robot 'r1' is not connected (connected to session 'arm': none)"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(Run("chain stop arm").exit_code, 1);  // nothing to stop
  EXPECT_EQ(Run("chain --help").exit_code, 0);
}

// `events --follow` ends only when asked: a server that goes away is an error (exit 3).
TEST_F(OldexctlServer, FollowingEventsFailsWhenTheServerGoesAway) {
  const std::string out = (dir_ / "follow.txt").string();
  testing::CommandResult followed;
  std::thread follow([&] {  // `timeout` ends it (124) should it wait on after all
    followed = testing::RunCommand("timeout 60 " + std::string(OLDEXCTL) + " events arm --follow " +
                                   "--server " + server_->address() + " > " + out + " 2>&1");
  });
  // The past events arrive first; then the server stops.
  testing::WaitUntil(
      [&] { return testing::ReadFile(out).find("configuration") != std::string::npos; },
      std::chrono::seconds(10), std::chrono::milliseconds(50));
  EXPECT_NE(testing::ReadFile(out).find("configuration"), std::string::npos)
      << testing::ReadFile(out);
  EXPECT_EQ(server_->Stop(), 0);
  follow.join();
  EXPECT_EQ(followed.exit_code, 3) << testing::ReadFile(out);
  EXPECT_NE(testing::ReadFile(out).find("ended the event stream"), std::string::npos)
      << testing::ReadFile(out);
}

TEST_F(OldexctlServer, BadAddressesSessionsAndNumbersGetOneClearError) {
  auto r = testing::RunCommand(std::string(OLDEXCTL) + " sessions --server 127.0.0.1:99999 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("the port '99999' is not a number from 1 to 65535"), std::string::npos)
      << r.out;
  const std::string csv = Write("fresh.csv", "theta2_01,theta2_02,behavior\n1,2,waving\n").string();
  r = Run("classify nosuch " + csv);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_EQ(r.out, "oldexctl: error: no session named 'nosuch'\n");  // no header, no file line
  r = Run("classify arm " + Write("bad.csv", "theta2_01,theta2_02\n1,2\n3,x4\n").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("bad.csv:3:3: expected a number for 'theta2_02', got 'x4'"),
            std::string::npos)
      << r.out;
}

// What a new user sees: help that says where the server is, names instead of -1, trees whose
// counts say which class they count, and pictures.
TEST_F(OldexctlServer, HelpSessionsAndTreesSayWhatTheyMean) {
  auto r = testing::RunCommand(std::string(OLDEXCTL) + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("$OLDEX_SERVER"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Exit codes: 0 done; 1 refused"), std::string::npos) << r.out;
  r = testing::RunCommand(std::string(OLDEXCTL) + " 2>&1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("Subcommands:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("classify"), std::string::npos) << r.out;

  ASSERT_EQ(Run("create empty").exit_code, 0);
  r = Run("session empty");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("current context none yet"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("depth all levels"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("-1"), std::string::npos) << r.out;

  r = Run("tree arm 0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // `arm` learned waving and cheer: the counts are in sorted class-name order.
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), "classes: cheer waving") << r.out;
  EXPECT_NE(r.out.find(" -> "), std::string::npos) << r.out;
  for (const char* format : {"svg", "png"}) {
    const std::string file = (dir_ / (std::string("tree.") + format)).string();
    r = Run("tree arm 0 --out " + file);  // the format from the extension
    ASSERT_EQ(r.exit_code, 0) << r.out;
    const std::string picture = testing::ReadFile(file);
    EXPECT_NE(picture.find(std::string(format) == "svg" ? "<svg" : "PNG"), std::string::npos);
  }
  r = Run("tree arm 0 --format svg");
  EXPECT_EQ(r.exit_code, 2) << r.out;
}

// Every server subcommand exits 3 when no server answers, naming where it looked.
TEST_F(OldexctlServer, EveryServerCommandExitsThreeWhenNoServerAnswers) {
  const std::string csv = Write("q.csv", "theta2_01,theta2_02\n1,2\n").string();
  const std::string file = Write("export.bin", "").string();
  for (const std::string& cmd : std::vector<std::string>{
           "sessions", "create x", "session x", "contexts x", "tree x", "diff x 0 1", "events x",
           "events x --follow", "export x " + (dir_ / "x.bin").string(), "import " + file,
           "delete x", "robots", "classify x " + csv, "chain start x --robots r1", "chain stop x",
           "chain status x", "token list", "token create --role admin", "token revoke t1"}) {
    const auto r = testing::RunCommand(std::string(OLDEXCTL) + " " + cmd +
                                       " --server 127.0.0.1:1 --timeout 5 2>&1");
    EXPECT_EQ(r.exit_code, 3) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find("cannot reach oldex-server at 127.0.0.1:1"), std::string::npos)
        << cmd << ": " << r.out;
  }
}

TEST_F(OldexctlServer, TheServerLogsTheAddressItBound) {
  EXPECT_NE(server_->log().find("serving plaintext on " + server_->address() + ";"),
            std::string::npos)
      << server_->log();
}

}  // namespace
}  // namespace oldex
