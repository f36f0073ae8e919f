// robot_commands.cc — oldexctl robots and chain start|stop|status.
#include "clients/oldexctl/chain_output.h"
#include "clients/oldexctl/server_call.h"

#include <grpcpp/grpcpp.h>

#include <cstdio>
#include <memory>
#include <optional>

#include "absl/strings/numbers.h"
#include "absl/strings/str_join.h"
#include "clients/common/connection.h"
#include "clients/common/proto_json.h"
#include "clients/oldexctl/command_error.h"
#include "common/util/cli_checks.h"
#include "common/util/exit_codes.h"
#include "oldex/v1/admin.grpc.pb.h"
#include "oldex/v1/learner.grpc.pb.h"

namespace oldex::oldexctl {

namespace {

void PrintChain(const v1::Chain& c) {
  std::printf("chain on %s: %s — %s\n  robots %s, behaviours %d, repetition %d of %d\n",
              c.session().c_str(), StateName(c.state()).c_str(), c.message().c_str(),
              absl::StrJoin(c.spec().robots(), ",").c_str(), c.spec().behaviors_size(),
              c.repetition(), c.spec().repetitions());
  if (c.done().empty()) return;
  std::printf("  %-10s %-10s %-10s %-14s %10s %10s\n", "REPETITION", "TEACHER", "STUDENT", "JOINTS",
              "MEAN ERR", "MAX ERR");
  for (const v1::RepetitionSummary& d : c.done()) {
    std::printf("  %-10d %-10s %-10s %-14s %10.2f %10.2f\n", d.repetition(), d.teacher().c_str(),
                d.student().c_str(), absl::StrJoin(d.joint_names(), ",").c_str(),
                d.mean_abs_error_deg(), d.max_abs_error_deg());
  }
}

// AddChainQuery adds `chain NAME SESSION`: one Admin call taking the session, answered with
// the chain.
template <typename Request>
void AddChainQuery(CLI::App& chain, const char* name, const char* help,
                   grpc::Status (v1::Admin::Stub::*method)(grpc::ClientContext*, const Request&,
                                                           v1::Chain*)) {
  Command k = NewCommand(chain, name, help, true);
  auto c = k.c;
  auto session = k.session;
  OnRun(k.app, c, [c, session, method](Stubs& s) {
    Request req;
    req.set_session(*session);
    const auto r = Call(*c, *s.admin, method, req);
    if (PrintedJson(*c, r)) return;
    PrintChain(r);
  });
}

void AddRobotsCommand(CLI::App& app) {
  Command k = NewCommand(app, "robots", "List the robots connected to the server now.", false);
  auto c = k.c;
  OnRun(k.app, c, [c](Stubs& s) {
    const auto r = Call(*c, *s.admin, &v1::Admin::Stub::ListRobots, v1::ListRobotsRequest{});
    if (PrintedJson(*c, r)) return;
    std::printf("%-16s %-16s %-8s %-16s %12s  %s\n", "ROBOT", "SESSION", "BODY", "JOINTS",
                "OBSERVATIONS", "STATE");
    for (const auto& x : r.robots()) {
      std::printf("%-16s %-16s %-8s %-16s %12llu  %s\n", x.robot_id().c_str(), x.session().c_str(),
                  x.virtual_body() ? "virtual" : "real",
                  absl::StrJoin(x.joint_names(), ",").c_str(),
                  static_cast<unsigned long long>(x.observations()), x.state().c_str());
    }
  });
}

void AddChainCommands(CLI::App& app) {
  CLI::App* chain = app.add_subcommand(
      "chain",
      "Run the imitation game on a session between connected robots: start, stop, "
      "status.");
  chain->require_subcommand(1);
  chain->footer(util::kExitCodesHelp);
  {
    Command k = NewCommand(*chain, "start",
                           "Start a chain: ROBOT... in turn (one robot imitates itself), the "
                           "behaviours, repetitions and an optional damage schedule.",
                           true);
    auto c = k.c;
    auto name = k.session;
    auto req = std::make_shared<v1::StartChainRequest>();
    auto robots = std::make_shared<std::vector<std::string>>();
    auto behaviors = std::make_shared<std::vector<std::string>>();
    auto damage = std::make_shared<std::vector<std::string>>();
    auto repetitions = std::make_shared<int>(20);
    auto fps = std::make_shared<double>(5);
    auto repair = std::make_shared<bool>(false);
    auto offline_timeout = std::make_shared<double>(600);
    k.app->add_option("--robots", *robots, "robot ids in turn, e.g. r1,r2")
        ->required()
        ->delimiter(',');
    k.app->add_option("--behaviors", *behaviors, "catalog behaviours (default: all nine)")
        ->delimiter(',');
    k.app->add_option("--repetitions", *repetitions, "repetitions of the game")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    k.app->add_option("--fps", *fps, "the performances' pace, frames per second")
        ->check(util::NumberIn(0.1, 1000))
        ->capture_default_str();
    k.app
        ->add_option("--damage", *damage,
                     "ROBOT:JOINT@REPETITION, e.g. r2:theta3@10 (r2 loses its elbow at "
                     "repetition 10)")
        ->delimiter(',');
    k.app
        ->add_option("--offline-timeout", *offline_timeout,
                     "seconds a robot may be offline (the chain paused) before the chain fails")
        ->check(util::NumberIn(1, 86400))
        ->capture_default_str();
    k.app->add_flag("--repair", *repair,
                    "repair every robot first (damage lasts until repaired or until its "
                    "daemon restarts, also across chains)");
    k.app->footer(std::string(util::kExitCodesHelp) +
                  "\nThe robots must be connected to SESSION (oldexctl robots).\nExample:\n  "
                  "oldexctl chain start demo --robots r1,r2 --repetitions 20 --damage r2:theta3@10 "
                  "--repair");
    OnRun(k.app, c,
          [c, name, req, robots, behaviors, damage, repetitions, fps, repair,
           offline_timeout](Stubs& s) {
            req->set_session(*name);
            for (const auto& r : *robots) req->add_robots(r);
            for (const auto& b : *behaviors) req->add_behaviors(b);
            req->set_repetitions(*repetitions);
            req->set_frames_per_second(*fps);
            req->set_repair(*repair);
            req->set_offline_timeout_s(*offline_timeout);
            for (const std::string& d : *damage) {
              const std::size_t colon = d.find(':'), at = d.find('@');
              int rep = 0;
              if (colon == std::string::npos || at == std::string::npos || at < colon ||
                  !absl::SimpleAtoi(d.substr(at + 1), &rep)) {
                throw UsageError("--damage is ROBOT:JOINT@REPETITION, e.g. r2:theta3@10; got '" +
                                 d + "'");
              }
              v1::DamageSpec* x = req->add_damage();
              x->set_robot_id(d.substr(0, colon));
              x->set_joint(d.substr(colon + 1, at - colon - 1));
              x->set_repetition(rep);
            }
            const auto r = Call(*c, *s.admin, &v1::Admin::Stub::StartChain, *req);
            if (PrintedJson(*c, r)) return;
            PrintChain(r);
          });
  }
  AddChainQuery<v1::StopChainRequest>(*chain, "stop",
                                      "Stop the session's chain after the command in flight.",
                                      &v1::Admin::Stub::StopChain);
  AddChainQuery<v1::GetChainRequest>(*chain, "status",
                                     "Show the session's chain: state, progress, and the error "
                                     "of the observations against the catalog per repetition.",
                                     &v1::Admin::Stub::GetChain);
}

}  // namespace

// AddRobotCommands adds `robots` and `chain start|stop|status`.
void AddRobotCommands(CLI::App& app) {
  AddRobotsCommand(app);
  AddChainCommands(app);
}

}  // namespace oldex::oldexctl
