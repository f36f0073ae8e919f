#include "clients/oldexctl/simulate_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/output_file.h"
#include "common/experiments/simulator.h"

namespace oldex::oldexctl {
namespace {

struct SimulateArgs {
  experiments::SimulatorOptions options;
  std::string broken = "none";
  std::string out = "-";
};

void Run(SimulateArgs a) {
  a.options.broken = a.broken == "one"    ? experiments::Broken::kOne
                     : a.broken == "both" ? experiments::Broken::kBoth
                                          : experiments::Broken::kNone;
  if (a.options.broken != experiments::Broken::kNone && a.options.break_at < 0) {
    throw CommandError{"--broken needs --break-at REPETITION", 2};
  }
  for (const std::string& b : a.options.behaviors) {
    bool known = false;
    for (const auto& t : behavior::PaperBehaviors()) known = known || t.name == b;
    if (!known) throw CommandError{"unknown behaviour '" + b + "'", 2};
  }
  OutputFile output(a.out);
  std::ostream& out = output.stream();
  out << "repetition,robot,simulated,behavior";
  for (const char* j : {"theta2", "theta3"}) {
    for (int f = 1; f <= behavior::kDefaultFrames; ++f) out << "," << behavior::AttributeName(j, f);
  }
  out << "\n";
  char num[32];
  for (const experiments::SimulatedSequence& s : experiments::Simulate(a.options)) {
    const behavior::JointSequence& q = s.sequence;
    out << q.iteration << "," << q.robot_id << "," << (s.simulated ? 1 : 0) << "," << q.label;
    for (const char* j : {"theta2", "theta3"}) {
      const auto it = std::find(q.joints.begin(), q.joints.end(), j);
      for (int f = 0; f < behavior::kDefaultFrames; ++f) {
        out << ",";
        if (it == q.joints.end()) continue;  // a lost joint: missing
        const double v =
            q.angles[static_cast<std::size_t>(it - q.joints.begin())][static_cast<std::size_t>(f)];
        if (std::isnan(v)) continue;
        std::snprintf(num, sizeof num, "%.2f", v);
        out << num;
      }
    }
    out << "\n";
  }
  output.Finish();
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Write the paper's behaviour data as CSV: nine behaviours over 20 repetitions of the "
      "imitation game, error accumulating as in Table I, robots that may lose the elbow.");
  cmd->footer(
      "Columns: repetition, robot, simulated, behavior, theta2_01..theta2_15, theta3_01..15.\n"
      "Example:\n"
      "  oldexctl simulate --seed 3 --break-at 12 --broken both --out run.csv\n"
      "  oldexctl replay run.csv --iteration repetition --label behavior --ignore "
      "robot,simulated\n" +
      std::string(util::kExitCodesHelp));
  experiments::SimulatorOptions& o = args->options;
  cmd->add_option("--seed", o.seed, "random seed (the same seed gives the same data)")
      ->capture_default_str();
  cmd->add_option("--repetitions", o.repetitions, "repetitions, the original included")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--instances", o.instances_per_behavior, "instances per behaviour and repetition")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_flag("--double-sided", o.double_sided, "error drifts both ways (paper Fig. 8)");
  cmd->add_option("--break-at", o.break_at, "repetition at which the elbow is lost")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--broken", args->broken, "which robots lose it: none, one (robot A), both")
      ->check(CLI::IsMember({"none", "one", "both"}))
      ->capture_default_str();
  cmd->add_option("--behaviors", o.behaviors, "behaviours to perform (default: all nine)")
      ->delimiter(',');
  cmd->add_option("--out", args->out, "output file; '-' for stdout")->capture_default_str();
  cmd->callback([args] { RunCommand([&] { Run(*args); }); });
}

}  // namespace oldex::oldexctl
