#include "clients/oldexctl/experiment_command.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <numeric>

#include "absl/strings/str_format.h"
#include "clients/oldexctl/command_error.h"
#include "common/experiments/paper_experiments.h"
#include "common/experiments/sensitivity_study.h"
#include "common/experiments/study.h"
#include "common/iti/render.h"

namespace oldex::oldexctl {
namespace {

using experiments::AccuracyByRepetition;
using experiments::Cell;
using experiments::ComparisonVariants;
using experiments::ConfigurationResult;
using experiments::ConfigurationStudy;
using experiments::DriftTrees;
using experiments::FirstDelimiter;
using experiments::FirstDrift;
using experiments::OutOfContext;
using experiments::RobotDrift;
using experiments::RobotDriftResult;
using experiments::SliceOne;
using experiments::SliceOneResult;
using experiments::StreamResult;
using experiments::TableTwo;
using experiments::TableTwoRow;
using experiments::Variant;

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
  if (!out.flush()) throw UsageError("cannot write " + p.string());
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

// Progress says on stderr what is being computed and how long the run has taken so far.
void Progress(const std::string& what) {
  static const auto start = std::chrono::steady_clock::now();
  const std::chrono::duration<double> t = std::chrono::steady_clock::now() - start;
  std::fprintf(stderr, "oldexctl: [%5.1f s] %s\n", t.count(), what.c_str());
}

std::string Percent(const Cell& c) {
  return c.available ? absl::StrFormat("%.1f %% ± %.1f", 100 * c.mean, 100 * c.sd) : "n/a";
}

std::string TableTwoSection(const fs::path& dir, std::uint64_t seed) {
  const std::vector<TableTwoRow> rows = TableTwo(seed);
  static const char* kScenario[] = {"No robots break down", "One robot breaks down",
                                    "Both robots break down"};
  static const char* kPaper[3][4] = {
      {"99.98 ± 6.67", "n/a", "n/a", "18.22 ± 2.18"},
      {"99.98 ± 6.67", "67.21 ± 4.76", "18.22 ± 2.18", "67.21 ± 4.76"},
      {"66.77 ± 3.24", "63.43 ± 6.69", "63.13 ± 7.79", "63.43 ± 6.69"}};
  std::string csv = "scenario,test,model,available,mean,sd\n";
  std::string table =
      "| training context | test original: model 1 | model 2 | model 2′ | test damaged: model 1 "
      "| model 2 | model 2′ |\n|---|---|---|---|---|---|---|\n";
  std::string paper =
      "| training context | test original: model 1 | model 2 | test damaged: model 1 | model 2 "
      "|\n|---|---|---|---|---|\n";
  static const char* kTest[] = {"original", "damaged"};
  static const char* kModel[] = {"1", "2", "2'"};
  for (std::size_t r = 0; r < rows.size(); ++r) {
    table += absl::StrFormat("| %s |", kScenario[r]);
    paper += absl::StrFormat("| %s |", kScenario[r]);
    for (int t = 0; t < 2; ++t) {
      for (int m = 0; m < 3; ++m) {
        const Cell& c = rows[r].cells[t][m];
        table += " " + Percent(c) + " |";
        csv += absl::StrFormat("%d,%s,%s,%d,%.4f,%.4f\n", r, kTest[t], kModel[m], c.available,
                               c.mean, c.sd);
      }
      for (int m = 0; m < 2; ++m) paper += absl::StrFormat(" %s |", kPaper[r][2 * t + m]);
    }
    table += "\n";
    paper += "\n";
  }
  WriteFile(dir / "table2.csv", csv);
  return "## Table II: models per configuration (§5.5.2)\n\n"
         "All nine behaviours, 20 repetitions, the elbow lost from repetition 10 on by robot A "
         "(one) or both robots; 10-fold cross-validation over the run's sequences, mean ± sd over "
         "folds. Model 1 is trained on the sequences with the elbow, model 2 on those without "
         "(the paper's \"trained exclusively\" on the damaged robot), model 2′ as OLDEX derives "
         "it (§3.3.3: model 1's instances with theta3 removed, plus the damaged ones). n/a: no "
         "training data for that model (no damaged robot when none breaks). When none breaks, the "
         "damaged test set comes from an independent run in which both robots "
         "break.\n\n**Ours**\n\n" +
         table + "\n**Paper** (%)\n\n" + paper +
         "\nData: `table2.csv`. The paper's claim is that the model of the matching "
         "configuration classifies best; compare each test column's models.\n\n";
}

// RenderTree writes NAME.dot and NAME.svg (Graphviz) with the nodes testing `marked` in red.
void RenderTree(const fs::path& dir, const std::string& name, const iti::Tree& tree,
                const std::vector<std::string>& marked, const std::string& title) {
  iti::DotOptions options{.title = title, .highlight = {}};
  for (std::uint32_t i = 0; i < tree.nodes().size(); ++i) {
    const iti::TreeNode& n = tree.nodes()[i];
    if (n.is_leaf) continue;
    const std::string& a = tree.schema().attributes()[n.test.attribute].name;
    if (std::find(marked.begin(), marked.end(), a) != marked.end()) options.highlight.insert(i);
  }
  WriteFile(dir / (name + ".dot"), iti::ToDot(tree, options));
  const std::string cmd = "dot -Tsvg '" + (dir / (name + ".dot")).string() + "' -o '" +
                          (dir / (name + ".svg")).string() + "'";
  if (std::system(cmd.c_str()) != 0) {
    throw CommandError{"Graphviz dot failed on " + name + ".dot (is graphviz installed?)"};
  }
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "none" : out;
}

// Minus: the names in `a` that are not in `b`.
std::vector<std::string> Minus(std::vector<std::string> a, std::vector<std::string> b) {
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  std::vector<std::string> out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::string DriftTreesSection(const fs::path& dir, std::uint64_t seed) {
  std::string out = "## The trees of the two drift contexts (Figs. 11, 12)\n\n";
  const std::optional<DriftTrees> d = FirstDrift(seed, seed + 1000);
  if (!d) return out + "OLDEX delimited no drift on this seed.\n\n";
  const std::vector<std::string> before = d->before.tree.TestedAttributes(),
                                 after = d->after.tree.TestedAttributes();
  const std::vector<std::string> dropped = Minus(d->old_tests, d->new_tests),
                                 picked = Minus(d->new_tests, d->old_tests),
                                 only_after = Minus(after, before),
                                 only_before = Minus(before, after);
  RenderTree(dir, "fig11", d->before.tree, dropped,
             absl::StrFormat("context 0: repetitions %d-%d", d->before.first_repetition,
                             d->before.last_repetition));
  RenderTree(dir, "fig11_trigger", d->trigger, picked,
             absl::StrFormat("context 0 + repetition %d: the tree OLDEX compared", d->repetition));
  RenderTree(dir, "fig12", d->after.tree, only_after,
             absl::StrFormat("context 1: repetitions %d-%d", d->after.first_repetition,
                             d->after.last_repetition));
  auto cuts = [](const iti::Tree& t) {
    std::string c;
    for (const iti::TreeNode& n : t.nodes()) {
      if (n.is_leaf) continue;
      c += absl::StrFormat("%s%s < %.1f", c.empty() ? "" : ", ",
                           t.schema().attributes()[n.test.attribute].name, n.test.cut);
    }
    return c;
  };
  return out +
         absl::StrFormat(
             "Paper: Fig. 11 is trained on repetitions 0–12, Fig. 12 on 13–20, both 100 %% "
             "accurate on test data of their own context; \"note the changes in the branch "
             "nodes\". Ours (seed %d, OLDEX defaults): adding repetition %d to the first context "
             "made ITI test {%s} where it had tested {%s}, so OLDEX closed it (repetitions %d–%d) "
             "and opened a second (repetitions %d–%d). Red nodes: in context 0, the tests the "
             "closing repetition replaced; in the compared tree, the tests it brought; in "
             "context 1, attributes context 0 does not test.\n\n"
             "| | repetitions | tests | same-context test accuracy | tests (preorder) |\n"
             "|---|---|---|---|---|\n"
             "| context 0 (cf. Fig. 11) | %d–%d | %d | %.1f %% | %s |\n"
             "| context 1 (cf. Fig. 12) | %d–%d | %d | %.1f %% | %s |\n\n"
             "%s\n\n![context 0](fig11.svg) ![compared](fig11_trigger.svg) "
             "![context 1](fig12.svg)\n\n",
             seed, d->repetition, Join(d->new_tests), Join(d->old_tests),
             d->before.first_repetition, d->before.last_repetition, d->after.first_repetition,
             d->after.last_repetition, d->before.first_repetition, d->before.last_repetition,
             d->before.tree.num_tests(), 100 * d->before.same_context_accuracy,
             cuts(d->before.tree), d->after.first_repetition, d->after.last_repetition,
             d->after.tree.num_tests(), 100 * d->after.same_context_accuracy, cuts(d->after.tree),
             only_after.empty() && only_before.empty()
                 ? "Here the two contexts' trees test the same attributes and the drift shows in "
                   "the cuts, which moved with the accumulated error; the attribute change that "
                   "delimited them was the compared tree's."
                 : absl::StrFormat("Context 0 alone tests %s; context 1 alone tests %s.",
                                   Join(only_before), Join(only_after)));
}

// Evidence: the study's numbers the choice of defaults rests on (filled by the sections).
struct Evidence {
  // Nine behaviours, ×0 and ×1; [paper, paper with warm-up 3, evidence (the default)].
  RobotDriftResult still[3], drifting[3];
  StreamResult stagger[3], sea[3];
  ConfigurationResult one_broken[2];  // missing patience 1, 2
};

bool IsDefault(const Variant& v) {
  const context::DelimiterOptions d;
  return v.options.rule == d.rule && v.options.confidence == d.confidence &&
         v.options.library_size == d.library_size;
}

// IsPaperDefault: the paper's rule with the options `--rule paper` defaults to.
bool IsPaperDefault(const Variant& v) {
  const context::DelimiterOptions d;
  return v.options.rule == context::Rule::kPaper && v.options.compare == d.compare &&
         v.options.compare_depth == d.compare_depth &&
         v.options.warmup_iterations == d.warmup_iterations;
}

std::string VariantName(const Variant& v) {
  return v.name + (IsDefault(v) ? " **[default]**" : "");
}

// Slots: 0 for the paper's rule (the first variant), 1 for the paper's rule with its default
// options, 2 for the defaults.
std::vector<int> Slots(const std::vector<Variant>& variants, std::size_t v) {
  std::vector<int> out;
  if (v == 0) out.push_back(0);
  if (IsPaperDefault(variants[v])) out.push_back(1);
  if (IsDefault(variants[v])) out.push_back(2);
  return out;
}

std::string SensitivitySection(const fs::path& dir, std::uint64_t seed, int seeds,
                               Evidence& evidence) {
  const std::vector<Variant> variants = ComparisonVariants();
  const double scales[] = {0, 0.5, 1, 2};
  std::string csv = "variant,behaviors,drift_scale,runs_with_drift,mean_delimiters,median_first\n";
  std::string table = "| comparison | behaviours |";
  for (double s : scales) table += absl::StrFormat(" drift ×%g |", s);
  table += "\n|---|---|---|---|---|---|\n";
  std::string gp_plot;
  for (std::size_t v = 0; v < variants.size(); ++v) {
    for (int all : {0, 1}) {
      const std::vector<std::string> behaviors =
          all ? std::vector<std::string>{} : behavior::kDriftSubset;
      table += absl::StrFormat("| %s | %s |", VariantName(variants[v]), all ? "nine" : "three");
      for (double s : scales) {
        const RobotDriftResult r = RobotDrift(variants[v], behaviors, s, seed, seeds);
        for (int slot : Slots(variants, v)) {
          if (all && s == 0) evidence.still[slot] = r;
          if (all && s == 1) evidence.drifting[slot] = r;
        }
        csv += absl::StrFormat("%d,%s,%g,%.3f,%.3f,%g\n", v, all ? "nine" : "three", s,
                               r.runs_with_drift, r.mean_delimiters, r.median_first);
        table += r.median_first < 0
                     ? absl::StrFormat(" %.1f / – |", r.mean_delimiters)
                     : absl::StrFormat(" %.1f / %g |", r.mean_delimiters, r.median_first);
      }
      table += "\n";
    }
  }
  WriteFile(dir / "sensitivity.csv", csv);
  // One curve per variant: drift delimiters per run against the drift scale, nine behaviours
  // (on three, all but the root-only variant coincide; see the table).
  std::string plot =
      "set terminal svg size 720,440 font 'Helvetica,11'\nset output 'sensitivity.svg'\n"
      "set datafile separator ','\nset key outside right\nset xlabel 'drift (× Table I per "
      "repetition)'\nset ylabel 'drift delimiters per run (20 repetitions)'\n"
      "set title 'Drift rule sensitivity, nine behaviours'\nplot ";
  for (std::size_t v = 0; v < variants.size(); ++v) {
    plot += absl::StrFormat(
        "%s'sensitivity.csv' every ::1 using ($1==%d && strcol(2) eq 'nine' ? $3 : 1/0):5 "
        "with linespoints title '%s'",
        v ? ", " : "", v, variants[v].name);
  }
  Plot(dir, "sensitivity", plot + "\n");
  return absl::StrFormat(
             "## Sensitivity of the drift rule (robot data)\n\n"
             "OLDEX on the simulator's data with the accumulating step scaled (×0: no drift, only "
             "the "
             "per-instance error, so every delimiter is false; ×1: Table I), %d seeds. Each cell: "
             "drift delimiters per run / median repetition of the first one. The slow drift has no "
             "true change point; the paper's reference is one delimiter, between repetitions 12 "
             "and "
             "13, for three behaviours at ×1.\n\n",
             seeds) +
         table + "\n![sensitivity](sensitivity.svg)\n\nData: `sensitivity.csv`.\n\n";
}

std::string StreamsSection(const fs::path& dir, std::uint64_t seed, int seeds, Evidence& evidence) {
  struct Named {
    std::string name, setup;
    std::function<experiments::Stream(std::uint64_t)> make;
  };
  const std::vector<Named> named = {
      {"STAGGER", "A→B→C→A→B→C, 40 examples per concept, iterations of 10 examples",
       [](std::uint64_t s) {
         return experiments::Stagger(
             {.seed = s, .concepts = "ABCABC", .per_concept = 40, .chunk = 10});
       }},
      {"SEA", "θ = 8, 9, 7, 9.5, 1,000 examples per concept, 10 % label noise, iterations of 100",
       [](std::uint64_t s) {
         return experiments::Sea({.seed = s, .per_concept = 1000, .chunk = 100});
       }},
  };
  std::string csv =
      "stream,variant,runs,changes,detected,missed,false_alarms,median_delay,false_per_1000,"
      "recurring_blocks,reused\n";
  std::string out = absl::StrFormat(
      "## Generality: STAGGER and SEA (known change points)\n\n%d seeds each. Detected/changes "
      "summed over runs; delay in iterations (first alarm at or after a change, before the "
      "next); false alarms per 1,000 examples; re-use = recurring concept blocks that ended on "
      "a context that had served that concept before.\n\n",
      seeds);
  for (const Named& n : named) {
    out += absl::StrFormat(
        "**%s** (%s)\n\n| comparison | detected | median delay | false per run | "
        "false / 1000 | re-used |\n|---|---|---|---|---|---|\n",
        n.name, n.setup);
    const std::vector<Variant> variants = ComparisonVariants();
    for (std::size_t v = 0; v < variants.size(); ++v) {
      Progress("  " + n.name + ": " + variants[v].name);
      const StreamResult r = StudyStream(n.make, variants[v], seed, seeds);
      for (int slot : Slots(variants, v))
        (n.name == "SEA" ? evidence.sea : evidence.stagger)[slot] = r;
      csv += absl::StrFormat("%s,%d,%d,%d,%d,%d,%d,%g,%.3f,%d,%d\n", n.name, v, r.runs, r.changes,
                             r.detected, r.missed, r.false_alarms, r.median_delay, r.false_per_1000,
                             r.recurring_blocks, r.reused);
      out += absl::StrFormat(
          "| %s | %d / %d | %s | %.1f | %.2f | %s |\n", VariantName(variants[v]), r.detected,
          r.changes, r.median_delay < 0 ? "–" : absl::StrFormat("%g", r.median_delay),
          static_cast<double>(r.false_alarms) / r.runs, r.false_per_1000,
          r.recurring_blocks ? absl::StrFormat("%d / %d", r.reused, r.recurring_blocks) : "–");
    }
    out += "\n";
  }
  WriteFile(dir / "streams.csv", csv);
  return out + "Data: `streams.csv`.\n\n";
}

std::string ConfigurationSection(std::uint64_t seed, int seeds, Evidence& evidence) {
  std::string out = absl::StrFormat(
      "## Configuration changes and missing patience\n\nAll nine behaviours, the elbow lost "
      "at repetition 10, %d seeds. *Matched*: repetitions learnt by a model of their own "
      "configuration (the joints their data have). With one robot broken the configuration "
      "alternates every repetition (robots take turns), so each change is a recurrence of the "
      "other robot's stored model.\n\n| robots breaking | missing patience | first change at "
      "| configuration events / run | recurrences / run | matched |\n|---|---|---|---|---|---|\n",
      seeds);
  for (experiments::Broken b : {experiments::Broken::kOne, experiments::Broken::kBoth}) {
    for (int patience : {1, 2}) {
      const ConfigurationResult r = ConfigurationStudy(b, 10, patience, seed, seeds);
      if (b == experiments::Broken::kOne) evidence.one_broken[patience - 1] = r;
      out += absl::StrFormat(
          "| %s | %d%s | %s | %.1f | %.1f | %.1f %% |\n",
          b == experiments::Broken::kOne ? "one" : "both", patience,
          patience == context::DelimiterOptions{}.missing_patience ? " **[default]**" : "",
          r.median_first < 0 ? "–" : absl::StrFormat("%g", r.median_first), r.configuration_events,
          r.recurrences, 100 * r.matched);
    }
  }
  return out + "\n";
}

// BaselinesSection: the study (common/experiments/study.h) — OLDEX's two rules beside the classic
// detectors on every study stream, with a plot of C-F1 and prequential accuracy.
std::string BaselinesSection(const fs::path& dir, std::uint64_t seed, int seeds) {
  const std::vector<experiments::NamedStream> named = experiments::StudyStreams();
  const std::vector<experiments::Method> methods =
      experiments::StudyMethods(context::DelimiterOptions{}.confidence);
  std::string csv =
      "stream,method,runs,changes,within3,median_delay,false_per_1000,contexts,concept_f1,"
      "accuracy\n";
  std::string wide = "stream";  // one row per stream: C-F1 of each method, then accuracy
  for (const char* measure : {"", " (accuracy)"}) {
    for (const experiments::Method& m : methods) wide += "," + m.name + measure;  // no commas
  }
  wide += "\n";
  std::string table =
      "| stream | method | detected within 3 | median delay | false / 1000 | contexts | C-F1 | "
      "accuracy |\n|---|---|---|---|---|---|---|---|\n";
  std::string setups, leads, trails;
  for (const experiments::NamedStream& n : named) {
    setups += absl::StrFormat("- **%s**: %s.\n", n.name, n.setup);
    std::vector<experiments::StudyRow> rows;
    for (const experiments::Method& m : methods) {
      Progress("  " + n.name + ": " + m.name);
      rows.push_back(experiments::Study(n, m, seed, seeds));
      const experiments::StudyRow& r = rows.back();
      csv += absl::StrFormat("%s,%s,%d,%d,%d,%g,%.3f,%.2f,%.4f,%.4f\n", n.name, m.name, r.runs,
                             r.changes, r.within3, r.median_delay, r.false_per_1000, r.contexts,
                             r.concept_f1, r.accuracy);
      table +=
          absl::StrFormat("| %s | %s | %s | %s | %.2f | %.1f | %.3f | %.1f %% |\n", n.name, m.name,
                          r.changes ? absl::StrFormat("%d / %d", r.within3, r.changes) : "–",
                          r.median_delay < 0 ? "–" : absl::StrFormat("%g", r.median_delay),
                          r.false_per_1000, r.contexts, r.concept_f1, 100 * r.accuracy);
    }
    wide += n.name;
    for (const auto& r : rows) wide += absl::StrFormat(",%.4f", r.concept_f1);
    for (const auto& r : rows) wide += absl::StrFormat(",%.4f", r.accuracy);
    wide += "\n";
    // The default (StudyMethods' first) against the best baseline (from the third on).
    double best_f1 = 0, best_accuracy = 0;
    for (std::size_t m = 2; m < rows.size(); ++m) {
      best_f1 = std::max(best_f1, rows[m].concept_f1);
      best_accuracy = std::max(best_accuracy, rows[m].accuracy);
    }
    const experiments::StudyRow& ours = rows[0];
    std::string& list =
        ours.concept_f1 >= best_f1 && ours.accuracy >= best_accuracy ? leads : trails;
    list += absl::StrFormat(
        "%s%s (C-F1 %.3f against the best baseline's %.3f, accuracy %.1f %% against %.1f %%)",
        list.empty() ? "" : "; ", n.name, ours.concept_f1, best_f1, 100 * ours.accuracy,
        100 * best_accuracy);
  }
  WriteFile(dir / "study.csv", csv);
  WriteFile(dir / "study_plot.csv", wide);
  const int k = static_cast<int>(methods.size());
  Plot(dir, "study",
       absl::StrFormat(
           "set terminal svg size 960,720 font 'Helvetica,11'\nset output 'study.svg'\n"
           "set datafile separator ','\nset style data histograms\n"
           "set style histogram clustered gap 1\nset style fill solid 0.8 border -1\n"
           "set key outside right\nset rmargin at screen 0.76\nset xtics rotate by -30\n"
           "set grid ytics\n"
           "set multiplot layout 2,1 title 'OLDEX beside the classic detectors (%d seeds)'\n"
           "set yrange [0:1.05]\nset ylabel 'C-F1'\n"
           "plot for [i=2:%d] 'study_plot.csv' using i:xtic(1) title columnhead\n"
           "unset key\nset yrange [0.5:1]\nset ylabel 'prequential accuracy'\n"
           "plot for [i=%d:%d] 'study_plot.csv' using i:xtic(1) title columnhead\n"
           "unset multiplot\n",
           seeds, k + 1, k + 2, 2 * k + 1));
  return absl::StrFormat(
             "## OLDEX beside the classic detectors (the study)\n\n"
             "Each method is tested, then trained, iteration by iteration (iterations of 100 "
             "examples unless said; one repetition per iteration in the imitation game), %d "
             "seeds per stream. DDM, ADWIN and Page–Hinkley each drive an ITI that restarts on "
             "an alarm; one ITI never restarts. *Detected within 3*: changes whose first alarm "
             "came at most 3 iterations after them (and before the next change); *false*: "
             "the other alarms, per 1,000 examples (on the imitation game with Table I's drift "
             "there is no change point, so every alarm counts as false); *C-F1*: for each true "
             "concept, the best F1 of any context's iterations against that concept's, averaged "
             "over concepts (1 when each concept has a context of its own, recurring or not); "
             "*accuracy*: prequential, each example classified before it is learnt.\n\n%s\n",
             seeds, setups) +
         table +
         absl::StrFormat(
             "\n![the study](study.svg)\n\nThe default (OLDEX evidence) is at or above every "
             "baseline on both C-F1 and accuracy on: %s.\n\nIt trails on: %s.\n\nData: "
             "`study.csv` (a median delay of -1: nothing detected); the plot's: `study_plot.csv`. "
             "`bench/oldex_rules --seeds N` prints the same numbers for `--seed 1`.\n\n",
             leads.empty() ? "none" : leads, trails.empty() ? "none" : trails);
}

std::string DefaultsSection(const Evidence& e) {
  const context::DelimiterOptions d;
  auto per_run = [](const StreamResult& r) {
    return r.runs ? static_cast<double>(r.false_alarms) / r.runs : 0.0;
  };
  return absl::StrFormat(
      "## The defaults, and why\n\nOLDEX's default rule is **evidence** (docs/oldex.md): a "
      "drift is a rise of the current model's test-then-train error, by Fisher's exact test at "
      "confidence %g, and a drift re-uses the stored context of the configuration that fits the "
      "new data (%d kept per configuration); **missing patience %d**. The paper's rule "
      "(`--rule paper`: the set of attributes tested by all decision nodes changes) stays by "
      "name, with a **warm-up of %d iterations** before a new context's tree is compared (the "
      "paper is silent on warm-up; warm-up 1 compares trees grown from one or two iterations, "
      "which change for want of data). From this run:\n\n"
      "- Nine behaviours, no drift (×0): %.1f false delimiters per run with the paper's rule, "
      "%.1f with warm-up %d, %.1f with the evidence rule.\n"
      "- Nine behaviours, Table I's drift (×1): %.1f delimiters per 20 repetitions with the "
      "paper's rule, %.1f with warm-up %d, %.1f with the evidence rule (a delimiter only where "
      "the model's error rose).\n"
      "- STAGGER: the paper's rule detects %d/%d changes with %.1f false alarms per run, "
      "warm-up %d %d/%d with %.1f, the evidence rule %d/%d with %.1f (and re-uses returning "
      "concepts' contexts: re-use column).\n"
      "- SEA: the paper's rule detects %d/%d, warm-up %d %d/%d, the evidence rule %d/%d. A "
      "threshold move keeps the tested attributes, so the paper's rule cannot see it; the error "
      "sees it when the move is large against the 10 %% label noise (θ 8 → 9 moves 8.5 %% of "
      "the examples, often within the test's noise for a few iterations of 100).\n"
      "- Missing patience %d: with one robot broken, configurations alternate every repetition; "
      "patience 1 matches %.1f %% of repetitions to a model of their configuration, patience 2 "
      "only %.1f %% (it never sees two absent repetitions in a row, so the broken robot's "
      "data train the original model). Raise it only for sources that drop out briefly (a "
      "camera that loses a marker).\n\n",
      d.confidence, d.library_size, d.missing_patience, d.warmup_iterations,
      e.still[0].mean_delimiters, e.still[1].mean_delimiters, d.warmup_iterations,
      e.still[2].mean_delimiters, e.drifting[0].mean_delimiters, e.drifting[1].mean_delimiters,
      d.warmup_iterations, e.drifting[2].mean_delimiters, e.stagger[0].detected,
      e.stagger[0].changes, per_run(e.stagger[0]), d.warmup_iterations, e.stagger[1].detected,
      e.stagger[1].changes, per_run(e.stagger[1]), e.stagger[2].detected, e.stagger[2].changes,
      per_run(e.stagger[2]), e.sea[0].detected, e.sea[0].changes, d.warmup_iterations,
      e.sea[1].detected, e.sea[1].changes, e.sea[2].detected, e.sea[2].changes, d.missing_patience,
      100 * e.one_broken[0].matched, 100 * e.one_broken[1].matched);
}

// AccuracySection: §5.4: ITI trained on all 20 repetitions, tested on every repetition.
std::string AccuracySection(const fs::path& dir, std::uint64_t seed) {
  Progress("ITI on all repetitions");
  const auto acc = AccuracyByRepetition(seed, seed + 1000);
  std::string csv = "repetition,accuracy\n";
  double worst = 1, sum = 0;
  for (const auto& r : acc) {
    csv += absl::StrFormat("%d,%.4f\n", r.repetition, r.accuracy);
    worst = std::min(worst, r.accuracy);
    sum += r.accuracy;
  }
  WriteFile(dir / "accuracy_by_repetition.csv", csv);
  return absl::StrFormat(
      "## ITI trained on all repetitions (§5.4)\n\n| | paper | ours |\n|---|---|---|\n"
      "| test accuracy, every repetition | 100 %% | mean %.1f %%, worst repetition %.1f %% |\n\n"
      "Per repetition: `accuracy_by_repetition.csv`.\n\n",
      100 * sum / static_cast<double>(acc.size()), 100 * worst);
}

// OutOfContextSection: Fig. 10: out-of-context accuracy.
std::string OutOfContextSection(const fs::path& dir, std::uint64_t seed) {
  Progress("out-of-context accuracy (Fig. 10)");
  const auto fig10 = OutOfContext(seed, seed + 1000);
  std::string csv = "percent,early_on_late,late_on_early\n";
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
  return "## Out-of-context accuracy (Fig. 10)\n\nPaper: accuracy improves sharply once about "
         "66 % of the repetitions are used, whichever end the training context is taken "
         "from.\n\n![Fig. 10](fig10.svg)\n\n" +
         table + "\n";
}

// DelimitersSection: §5.5.1: where OLDEX places the drift delimiter, over seeds.
std::string DelimitersSection(const fs::path& dir, std::uint64_t base_seed, int seeds) {
  Progress("OLDEX delimiter placement over seeds");
  std::string csv = "seed,first_delimiter_repetition\n";
  std::map<int, int> histogram;
  std::string list;
  for (int i = 0; i < seeds; ++i) {
    const std::uint64_t seed = base_seed + static_cast<std::uint64_t>(i);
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
  return absl::StrFormat(
      "## Where OLDEX places the drift delimiter (§5.5.1)\n\nPaper: one run, the attribute "
      "choice changes between repetitions 12 and 13. Ours, with OLDEX's defaults "
      "(tested-attribute sets over all decision nodes, warm-up %d; see the last section), %d "
      "seeds: first delimiter at %s.\n\n![delimiters](delimiters.svg)\n\n",
      context::DelimiterOptions{}.warmup_iterations, seeds, list);
}

// SliceOneSection: SLICE-1: time as an attribute of a batch tree (the paper's baseline).
std::string SliceOneSection(const fs::path& dir, std::uint64_t base_seed, int seeds) {
  Progress("SLICE-1 baseline");
  std::string csv = "seed,tests,time_tests,shallowest_time_depth,time_cuts\n";
  int tested = 0;
  std::string cuts_seen;
  for (int i = 0; i < seeds; ++i) {
    const std::uint64_t seed = base_seed + static_cast<std::uint64_t>(i);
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
  return absl::StrFormat(
      "## SLICE-1 baseline (repetition as an attribute, batch tree)\n\n| | paper | ours |\n"
      "|---|---|---|\n| does the tree test time? | no | in %d of %d seeds |\n\n%s\n\n"
      "Per seed: `slice1.csv`.\n\n",
      tested, seeds, cuts_seen.empty() ? "No seed's tree tests the repetition." : cuts_seen);
}

void Run(const ExperimentArgs& a) {
  if (a.which != "paper") throw CommandError{"unknown experiment '" + a.which + "'", 2};
  const fs::path dir(a.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw UsageError("cannot create " + a.out + ": " + ec.message());
  std::string report =
      "# The paper's experiments, reproduced\n\n"
      "Regenerate: `oldexctl experiment paper --out " +
      a.out +
      "`. Data come from "
      "`oldexctl simulate` (common/experiments/simulator.h): nine behaviours, 20 repetitions, "
      "Table I's error accumulating, 5 instances per behaviour and repetition; test data are an "
      "independent run (seed + 1000).\n\n";

  report += AccuracySection(dir, a.base_seed);
  report += OutOfContextSection(dir, a.base_seed);
  report += DelimitersSection(dir, a.base_seed, a.seeds);
  report += SliceOneSection(dir, a.base_seed, a.seeds);

  Progress("Table II: 10-fold cross-validation, robots breaking down");
  report += TableTwoSection(dir, a.base_seed);
  Progress("trees of the two drift contexts (Figs. 11, 12)");
  report += DriftTreesSection(dir, a.base_seed);
  Progress("sensitivity of the drift rule (robot data)");
  Evidence evidence;
  report += SensitivitySection(dir, a.base_seed, a.seeds, evidence);
  Progress("generality: STAGGER and SEA");
  report += StreamsSection(dir, a.base_seed, a.seeds, evidence);
  Progress("configuration changes and missing patience");
  report += ConfigurationSection(a.base_seed, a.seeds, evidence);
  Progress("the study: OLDEX beside the classic detectors");
  report += BaselinesSection(dir, a.base_seed, a.seeds);
  report += DefaultsSection(evidence);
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
  cmd->footer(
      "Example:\n  oldexctl experiment paper --out out/paper && open out/paper/report.md\n" +
      std::string(util::kExitCodesHelp));
  cmd->add_option("WHICH", args->which, "the experiment set: paper")
      ->check(CLI::IsMember({"paper"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "directory for the report, data and plots")->required();
  cmd->add_option("--seeds", args->seeds,
                  "seeds for each study (delimiter placement, sensitivity, streams, baselines)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", args->base_seed, "first seed")->capture_default_str();
  cmd->callback([args] { RunCommand([&] { Run(*args); }); });
}

}  // namespace oldex::oldexctl
