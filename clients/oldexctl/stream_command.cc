#include "clients/oldexctl/stream_command.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/output_file.h"
#include "common/experiments/streams.h"
#include "common/util/cli_checks.h"

namespace oldex::oldexctl {
namespace {

// Options left at -1 keep the chosen stream's own default (docs/streams.md).
struct StreamArgs {
  std::string which = "stagger";
  std::uint64_t seed = 1;
  std::string concepts;
  std::vector<double> thresholds = experiments::SeaOptions{}.thresholds;
  std::vector<int> functions = experiments::AgrawalOptions{}.functions;
  int per_concept = -1;
  int chunk = -1;
  double noise = -1;
  int dimensions = -1;
  int transition = -1;
  int classes = -1;
  int centroids = -1;
  double speed = -1;
  std::string out = "-";
};

template <typename T>
void Override(T& option, T given) {
  if (given >= 0) option = given;
}

// CheckLetters refuses concept letters a stream does not define.
void CheckLetters(const std::string& concepts, const std::string& allowed, const char* stream) {
  if (concepts.empty()) throw CommandError{"--concepts: give at least one concept", 2};
  for (char c : concepts) {
    if (allowed.find(c) == std::string::npos) {
      throw CommandError{
          std::string("--concepts: '") + c + "' is not a " + stream + " concept (" + allowed + ")",
          2};
    }
  }
}

const char* const kLetters = "ABCDEFGHIJKLMNOPQRSTUVWXYZ";

experiments::Stream Generate(const StreamArgs& a) {
  const std::string concepts = a.concepts.empty() ? "ABCA" : a.concepts;
  if (a.which == "stagger") {
    CheckLetters(concepts, "ABC", "STAGGER");
    experiments::StaggerOptions o{.seed = a.seed, .concepts = concepts};
    Override(o.per_concept, a.per_concept);
    Override(o.chunk, a.chunk);
    return experiments::Stagger(o);
  }
  if (a.which == "sea") {
    experiments::SeaOptions o{.seed = a.seed, .thresholds = a.thresholds};
    Override(o.per_concept, a.per_concept);
    Override(o.chunk, a.chunk);
    Override(o.noise, a.noise);
    return experiments::Sea(o);
  }
  if (a.which == "agrawal") {
    for (int f : a.functions) {
      if (f < 1 || f > 10) {
        throw CommandError{
            "--functions: " + std::to_string(f) + " is not an AGRAWAL function (1 to 10)", 2};
      }
    }
    experiments::AgrawalOptions o{.seed = a.seed, .functions = a.functions};
    Override(o.per_concept, a.per_concept);
    Override(o.chunk, a.chunk);
    Override(o.noise, a.noise);
    return experiments::Agrawal(o);
  }
  CheckLetters(concepts, kLetters, a.which == "hyperplane" ? "hyperplane" : "RBF");
  if (a.which == "hyperplane") {
    experiments::HyperplaneOptions o{.seed = a.seed, .concepts = concepts};
    Override(o.dimensions, a.dimensions);
    Override(o.per_concept, a.per_concept);
    Override(o.chunk, a.chunk);
    Override(o.transition, a.transition);
    Override(o.noise, a.noise);
    return experiments::Hyperplane(o);
  }
  experiments::RbfOptions o{.seed = a.seed, .concepts = concepts};
  Override(o.dimensions, a.dimensions);
  Override(o.classes, a.classes);
  Override(o.centroids, a.centroids);
  Override(o.per_concept, a.per_concept);
  Override(o.chunk, a.chunk);
  Override(o.speed, a.speed);
  return experiments::Rbf(o);
}

void Run(const StreamArgs& a) {
  const experiments::Stream s = Generate(a);
  OutputFile output(a.out);
  std::ostream& out = output.stream();
  out << "iteration,concept";
  for (const std::string& name : s.attributes) out << "," << name;
  out << ",class\n";
  char num[32];
  for (const experiments::StreamExample& x : s.examples) {
    out << x.chunk + 1 << "," << s.block_concepts[static_cast<std::size_t>(x.block)];
    for (const std::string& name : s.attributes) {
      const context::Value& v = x.example.values.at(name);
      if (const double* d = std::get_if<double>(&v)) {  // whole numbers (ages, years) as such
        std::snprintf(num, sizeof num, *d == std::trunc(*d) ? "%.0f" : "%.6f", *d);
        out << "," << num;
      } else {
        out << "," << std::get<std::string>(v);
      }
    }
    out << "," << x.example.label << "\n";
  }
  output.Finish();
  std::string changes;
  for (int c : s.changes) changes += (changes.empty() ? "" : ", ") + std::to_string(c + 1);
  std::fprintf(stderr,
               "oldexctl: %zu examples in %d iterations; concepts change at iteration%s %s\n",
               s.examples.size(), s.chunks, s.changes.size() == 1 ? "" : "s",
               changes.empty() ? "(none)" : changes.c_str());
}

}  // namespace

void AddStreamCommand(CLI::App& app) {
  auto args = std::make_shared<StreamArgs>();
  CLI::App* cmd = app.add_subcommand(
      "stream",
      "Write a benchmark stream with known change points as CSV (docs/streams.md): STAGGER "
      "(symbolic, recurring concepts), SEA (numeric, moving threshold), AGRAWAL (loan "
      "applicants, ten functions), hyperplane (rotating, gradual drift) or RBF (moving "
      "Gaussian centroids).");
  cmd->footer(
      "Columns: iteration (1-based chunk), concept (the truth, not for learning), the "
      "attributes, class.\nThe iterations at which the concept changes are printed on stderr.\n"
      "Defaults per stream (per-concept, chunk, noise): stagger 40, 10, 0; sea 2500, 250, 0.1; "
      "agrawal 1500, 100, 0.05; hyperplane 2000, 100, 0.05; rbf 2000, 100, 0.\n"
      "Examples:\n"
      "  oldexctl stream stagger --concepts ABCABC --out stagger.csv\n"
      "  oldexctl stream agrawal --functions 1,3,5,1,3,5 --out agrawal.csv\n"
      "  oldexctl replay agrawal.csv --iteration iteration --label class --ignore concept\n" +
      std::string(util::kExitCodesHelp));
  cmd->add_option("WHICH", args->which, "stagger, sea, agrawal, hyperplane or rbf")
      ->check(CLI::IsMember({"stagger", "sea", "agrawal", "hyperplane", "rbf"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed (the same seed gives the same stream)")
      ->capture_default_str();
  cmd->add_option("--concepts", args->concepts,
                  "STAGGER (A, B, C), hyperplane and RBF (any capital letters): concept blocks "
                  "in order; a letter that returns brings its concept back (default ABCA)");
  cmd->add_option("--thresholds", args->thresholds, "SEA: one threshold per block")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--functions", args->functions, "AGRAWAL: one function (1-10) per block")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--per-concept", args->per_concept, "examples per block")
      ->check(CLI::Range(1, 10000000));
  cmd->add_option("--chunk", args->chunk, "examples per iteration")->check(CLI::Range(1, 10000000));
  cmd->add_option("--noise", args->noise,
                  "SEA, AGRAWAL, hyperplane: probability of flipping a label")
      ->check(util::NumberIn(0, 1));
  cmd->add_option("--dimensions", args->dimensions, "hyperplane, RBF: attributes (default 10)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--transition", args->transition,
                  "hyperplane: examples over which the weights move to the next concept's "
                  "(default 500)")
      ->check(CLI::Range(0, 10000000));
  cmd->add_option("--classes", args->classes, "RBF: classes (default 2)")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--centroids", args->centroids, "RBF: centroids per concept (default 50)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--speed", args->speed,
                  "RBF: distance each centroid moves per example (default 0.0001)")
      ->check(util::NumberIn(0, 1));
  cmd->add_option("--out", args->out, "output file; '-' for stdout")->capture_default_str();
  cmd->callback([args] { RunCommand([&] { Run(*args); }); });
}

}  // namespace oldex::oldexctl
