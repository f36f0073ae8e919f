#include "clients/oldexctl/experiment_command.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>

#include "absl/strings/str_format.h"
#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/paper_experiments.h"

namespace oldex::oldexctl {
namespace {

namespace fs = std::filesystem;

struct ExperimentArgs {
  std::string which = "paper";
  std::string out;
  int seeds = 10;
  std::uint64_t base_seed = 1;
};

void WriteFile(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::trunc);
  out << text;
  if (!out.flush()) throw CommandError{"cannot write " + p.string()};
}

// Plot runs gnuplot on a script kept beside the data, so a plot can be redrawn by hand.
void Plot(const fs::path& dir, const std::string& name, const std::string& script) {
  const fs::path gp = dir / (name + ".gp");
  WriteFile(gp, script);
  const std::string cmd = "cd '" + dir.string() + "' && gnuplot '" + gp.filename().string() + "'";
  if (std::system(cmd.c_str()) != 0) {
    throw CommandError{"gnuplot failed on " + gp.string() + " (is gnuplot installed?)"};
  }
}

void Progress(const char* what) { std::fprintf(stderr, "oldexctl: %s\n", what); }

void Run(const ExperimentArgs& a) {
  if (a.which != "paper") throw CommandError{"unknown experiment '" + a.which + "'", 2};
  const fs::path dir(a.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw CommandError{"cannot create " + a.out + ": " + ec.message()};
  std::string report =
      "# The paper's experiments, reproduced\n\n"
      "Regenerate: `oldexctl experiment paper --out " +
      a.out +
      "`. Data come from "
      "`oldexctl simulate` (common/behavior/simulator.h): nine behaviours, 20 repetitions, "
      "Table I's error accumulating, 5 instances per behaviour and repetition; test data are an "
      "independent run (seed + 1000).\n\n";

  // §5.4: ITI trained on all 20 repetitions, tested on every repetition.
  Progress("ITI on all repetitions");
  const auto acc = AccuracyByRepetition(a.base_seed, a.base_seed + 1000);
  std::string csv = "repetition,accuracy\n";
  double worst = 1, sum = 0;
  for (const auto& r : acc) {
    csv += absl::StrFormat("%d,%.4f\n", r.repetition, r.accuracy);
    worst = std::min(worst, r.accuracy);
    sum += r.accuracy;
  }
  WriteFile(dir / "accuracy_by_repetition.csv", csv);
  report += absl::StrFormat(
      "## ITI trained on all repetitions (§5.4)\n\n| | paper | ours |\n|---|---|---|\n"
      "| test accuracy, every repetition | 100 %% | mean %.1f %%, worst repetition %.1f %% |\n\n"
      "Per repetition: `accuracy_by_repetition.csv`.\n\n",
      100 * sum / static_cast<double>(acc.size()), 100 * worst);

  // Fig. 10: out-of-context accuracy.
  Progress("out-of-context accuracy (Fig. 10)");
  const auto fig10 = OutOfContext(a.base_seed, a.base_seed + 1000);
  csv = "percent,early_on_late,late_on_early\n";
  std::string table =
      "| trained on | early → tested on late | late → tested on early |\n|---|---|---|\n";
  for (const auto& p : fig10) {
    csv += absl::StrFormat("%d,%.4f,%.4f\n", p.percent, p.early_on_late, p.late_on_early);
    table += absl::StrFormat("| %d %% | %.1f %% | %.1f %% |\n", p.percent, 100 * p.early_on_late,
                             100 * p.late_on_early);
  }
  WriteFile(dir / "fig10.csv", csv);
  Plot(dir, "fig10",
       "set terminal svg size 640,400 font 'Helvetica,12'\nset output 'fig10.svg'\n"
       "set datafile separator ','\nset key bottom right\nset yrange [0:1.05]\n"
       "set xlabel 'repetitions used to train (%)'\nset ylabel 'out-of-context test accuracy'\n"
       "set title 'Fig. 10: out-of-context accuracy (waving, hail\\_cab, cheer)'\n"
       "plot 'fig10.csv' every ::1 using 1:2 with linespoints dt 2 title 'trained early, tested "
       "late', "
       "'' every ::1 using 1:3 with linespoints dt 3 title 'trained late, tested early'\n");
  report +=
      "## Out-of-context accuracy (Fig. 10)\n\nPaper: accuracy improves sharply once about "
      "66 % of the repetitions are used, whichever end the training context is taken "
      "from.\n\n![Fig. 10](fig10.svg)\n\n" +
      table + "\n";

  // §5.5.1: where OLDEX places the drift delimiter, over seeds.
  Progress("OLDEX delimiter placement over seeds");
  csv = "seed,first_delimiter_repetition\n";
  std::map<int, int> histogram;
  std::string list;
  for (int i = 0; i < a.seeds; ++i) {
    const std::uint64_t seed = a.base_seed + static_cast<std::uint64_t>(i);
    const int at = FirstDelimiter(seed);
    csv += absl::StrFormat("%d,%d\n", seed, at);
    ++histogram[at];
    list += absl::StrFormat("%s%s", list.empty() ? "" : ", ", at < 0 ? "none" : std::to_string(at));
  }
  WriteFile(dir / "delimiters.csv", csv);
  std::string hist = "repetition,seeds\n";
  for (const auto& [at, n] : histogram) hist += absl::StrFormat("%d,%d\n", at, n);
  WriteFile(dir / "delimiters_histogram.csv", hist);
  Plot(dir, "delimiters",
       "set terminal svg size 640,400 font 'Helvetica,12'\nset output 'delimiters.svg'\n"
       "set datafile separator ','\nset style fill solid 0.6\nset boxwidth 0.8\n"
       "set xrange [-1.5:20]\nset xlabel 'first drift delimiter at repetition (-1 = none)'\n"
       "set ylabel 'seeds'\nset title 'Where OLDEX delimits the drift (paper: 12 | 13)'\n"
       "plot 'delimiters_histogram.csv' every ::1 using 1:2 with boxes notitle\n");
  report += absl::StrFormat(
      "## Where OLDEX places the drift delimiter (§5.5.1)\n\nPaper: one run, the attribute "
      "choice changes between repetitions 12 and 13. Ours, with OLDEX's provisional defaults "
      "(tested-attribute sets over all decision nodes, warm-up 1), %d seeds: first delimiter at "
      "%s.\n\n![delimiters](delimiters.svg)\n\n",
      a.seeds, list);

  // SLICE-1: time as an attribute of a batch tree.
  Progress("SLICE-1 baseline");
  csv = "seed,tests,time_tests,shallowest_time_depth,time_cuts\n";
  int tested = 0;
  std::string cuts_seen;
  for (int i = 0; i < a.seeds; ++i) {
    const std::uint64_t seed = a.base_seed + static_cast<std::uint64_t>(i);
    const SliceOneResult s = SliceOne(seed);
    std::string cuts;
    for (double c : s.cuts) cuts += absl::StrFormat("%s%g", cuts.empty() ? "" : " ", c);
    csv +=
        absl::StrFormat("%d,%d,%d,%d,%s\n", seed, s.tests, s.cuts.size(), s.shallowest_depth, cuts);
    tested += !s.cuts.empty();
    if (!s.cuts.empty()) {
      cuts_seen += absl::StrFormat("%sseed %d: repetition < %s (depth %d)",
                                   cuts_seen.empty() ? "" : "; ", seed, cuts, s.shallowest_depth);
    }
  }
  WriteFile(dir / "slice1.csv", csv);
  report += absl::StrFormat(
      "## SLICE-1 baseline (repetition as an attribute, batch tree)\n\n| | paper | ours |\n"
      "|---|---|---|\n| does the tree test time? | no | in %d of %d seeds |\n\n%s\n\n"
      "Per seed: `slice1.csv`.\n\n",
      tested, a.seeds, cuts_seen.empty() ? "No seed's tree tests the repetition." : cuts_seen);

  report +=
      "## Not reproduced yet\n\nTable II (10-fold CV of original and "
      "damaged models), the trees of the two drift contexts (Figs. 11, 12) and the sensitivity "
      "and generality study (STAGGER, SEA) are still to come (issue 3).\n";
  WriteFile(dir / "report.md", report);
  std::printf("wrote %s/report.md\n", a.out.c_str());
}

}  // namespace

void AddExperimentCommand(CLI::App& app) {
  auto args = std::make_shared<ExperimentArgs>();
  CLI::App* cmd = app.add_subcommand(
      "experiment",
      "Reproduce the paper's experiments and write CSV data, plots (gnuplot) and a Markdown "
      "report next to the paper's figures.");
  cmd->footer("Example:\n  oldexctl experiment paper --out out/paper && open out/paper/report.md");
  cmd->add_option("WHICH", args->which, "the experiment set: paper")
      ->check(CLI::IsMember({"paper"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "directory for the report, data and plots")->required();
  cmd->add_option("--seeds", args->seeds, "seeds for the delimiter-placement study")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", args->base_seed, "first seed")->capture_default_str();
  cmd->callback([args] { RunCommand([&] { Run(*args); }); });
}

}  // namespace oldex::oldexctl
