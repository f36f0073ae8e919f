#include "clients/oldexctl/stream_command.h"

#include <cstdio>
#include <memory>

#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/output_file.h"
#include "common/streams/streams.h"

namespace oldex::oldexctl {
namespace {

struct StreamArgs {
  std::string which = "stagger";
  std::uint64_t seed = 1;
  std::string concepts = "ABCA";
  std::vector<double> thresholds = streams::SeaOptions{}.thresholds;
  int per_concept = -1;  // -1: the stream's own default
  int chunk = -1;
  double noise = streams::SeaOptions{}.noise;
  std::string out = "-";
};

void Run(const StreamArgs& a) {
  streams::Stream s;
  if (a.which == "stagger") {
    streams::StaggerOptions o{.seed = a.seed, .concepts = a.concepts};
    for (char c : a.concepts) {
      if (c != 'A' && c != 'B' && c != 'C') {
        throw CommandError{
            std::string("--concepts: '") + c + "' is not a STAGGER concept (A, B, C)", 2};
      }
    }
    if (a.per_concept > 0) o.per_concept = a.per_concept;
    if (a.chunk > 0) o.chunk = a.chunk;
    s = streams::Stagger(o);
  } else {
    streams::SeaOptions o{.seed = a.seed, .thresholds = a.thresholds, .noise = a.noise};
    if (a.per_concept > 0) o.per_concept = a.per_concept;
    if (a.chunk > 0) o.chunk = a.chunk;
    s = streams::Sea(o);
  }
  OutputFile output(a.out);
  std::ostream& out = output.stream();
  const bool stagger = a.which == "stagger";
  out << (stagger ? "iteration,concept,size,color,shape,class\n"
                  : "iteration,concept,f1,f2,f3,class\n");
  char num[32];
  for (const streams::StreamExample& x : s.examples) {
    out << x.chunk + 1 << "," << s.block_concepts[static_cast<std::size_t>(x.block)];
    for (const char* name : stagger ? std::vector<const char*>{"size", "color", "shape"}
                                    : std::vector<const char*>{"f1", "f2", "f3"}) {
      const context::Value& v = x.example.values.at(name);
      if (const double* d = std::get_if<double>(&v)) {
        std::snprintf(num, sizeof num, "%.6f", *d);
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
      "Write a benchmark stream with known change points as CSV (docs/streams.md): "
      "STAGGER (symbolic, recurring concepts) or SEA (numeric, moving threshold, label noise).");
  cmd->footer(
      "Columns: iteration (1-based chunk), concept (the truth, not for learning), the "
      "attributes, class.\nThe iterations at which the concept changes are printed on stderr.\n"
      "Example:\n"
      "  oldexctl stream stagger --concepts ABCABC --out stagger.csv\n"
      "  oldexctl replay stagger.csv --iteration iteration --label class --ignore concept\n" +
      std::string(util::kExitCodesHelp));
  cmd->add_option("WHICH", args->which, "stagger or sea")
      ->check(CLI::IsMember({"stagger", "sea"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "random seed (the same seed gives the same stream)")
      ->capture_default_str();
  cmd->add_option("--concepts", args->concepts, "STAGGER: concept blocks in order, e.g. ABCABC")
      ->capture_default_str();
  cmd->add_option("--thresholds", args->thresholds, "SEA: one threshold per block")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--per-concept", args->per_concept,
                  "examples per block (default: STAGGER 40, SEA 2500)")
      ->check(CLI::Range(1, 10000000));
  cmd->add_option("--chunk", args->chunk, "examples per iteration (default: STAGGER 10, SEA 250)")
      ->check(CLI::Range(1, 10000000));
  cmd->add_option("--noise", args->noise, "SEA: probability of flipping a label")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "output file; '-' for stdout")->capture_default_str();
  cmd->callback([args] { RunCommand([&] { Run(*args); }); });
}

}  // namespace oldex::oldexctl
