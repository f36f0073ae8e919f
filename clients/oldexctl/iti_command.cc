#include "clients/oldexctl/iti_command.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"
#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/tree_output.h"
#include "common/dataset/dataset.h"
#include "common/iti/inducer.h"
#include "common/iti/prune.h"
#include "common/iti/render.h"

namespace oldex::oldexctl {
namespace {

struct ItiArgs {
  std::string data;
  std::string class_column;
  std::string names;
  bool batch = false;
  bool incremental = false;
  std::int64_t shuffle_seed = -1;
  std::size_t chunk = 1;
  bool lazy = false;
  std::string restructure = "rebuild";
  bool prune = false;
  std::string metric = "ks";
  std::uint32_t max_depth = iti::kDefaultMaxDepth;
  std::string test;
  bool predictions = false;
  std::string tree_out;
  std::string format;
  bool quiet = false;
  std::vector<std::string> numeric, symbolic;  // declared column kinds (CSV)
};

using Clock = std::chrono::steady_clock;

double MillisSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Progress prints a line to stderr at most every two seconds while a long job runs.
class Progress {
 public:
  Progress(bool quiet, std::size_t total) : quiet_(quiet), total_(total) {}
  void Update(std::size_t done) {
    if (quiet_ || Clock::now() - last_ < std::chrono::seconds(2)) return;
    last_ = Clock::now();
    std::fprintf(stderr, "oldexctl: trained %zu of %zu instances (%.0f%%)\n", done, total_,
                 100.0 * static_cast<double>(done) / static_cast<double>(total_));
  }

 private:
  bool quiet_;
  std::size_t total_;
  Clock::time_point last_ = Clock::now();
};

iti::Inducer Train(const dataset::Dataset& d, const ItiArgs& a, iti::Metric metric) {
  const iti::InducerOptions options{
      .metric = metric,
      .restructure = iti::ParseRestructure(a.restructure).value_or(iti::Restructure::kRebuild),
      .lazy = a.lazy,
      .max_depth = a.max_depth};
  if (!a.incremental) {
    auto built = iti::Inducer::BuildBatch(d.schema, d.instances, options);
    if (!built.ok()) throw CommandError{std::string(built.status().message())};  // refused
    return *std::move(built);
  }
  std::vector<std::size_t> order(d.instances.size());
  std::iota(order.begin(), order.end(), 0);
  if (a.shuffle_seed >= 0) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(a.shuffle_seed));
    std::shuffle(order.begin(), order.end(), rng);
  }
  iti::Inducer iti(d.schema, options);
  Progress progress(a.quiet, order.size());
  std::vector<iti::Instance> chunk;
  for (std::size_t i = 0; i < order.size(); i += a.chunk) {
    chunk.clear();
    for (std::size_t j = i; j < std::min(order.size(), i + a.chunk); ++j) {
      chunk.push_back(d.instances[order[j]]);
    }
    auto added = iti.AddBatch(chunk);
    if (!added.ok()) throw CommandError{std::string(added.status().message())};
    progress.Update(i + chunk.size());
  }
  return iti;
}

void Evaluate(const iti::Tree& tree, const dataset::Dataset& test, const ItiArgs& a) {
  const std::vector<std::string>& classes = test.schema.classes();
  const std::size_t k = classes.size();
  std::vector<std::vector<std::size_t>> confusion(k, std::vector<std::size_t>(k, 0));
  std::size_t right = 0;
  if (a.predictions) std::cout << "line,actual,predicted,probability\n";
  for (std::size_t i = 0; i < test.instances.size(); ++i) {
    const iti::Instance& x = test.instances[i];
    const iti::Prediction p = tree.Classify(x);
    ++confusion[x.label][p.label];
    right += p.label == x.label;
    if (a.predictions) {
      std::printf("%zu,%s,%s,%.4f\n", test.lines[i], classes[x.label].c_str(),
                  classes[p.label].c_str(), p.probabilities[p.label]);
    }
  }
  const double n = static_cast<double>(test.instances.size());
  std::printf("accuracy: %.2f%% (%zu of %zu) on %s\n",
              n ? 100.0 * static_cast<double>(right) / n : 0.0, right, test.instances.size(),
              a.test.empty() ? a.data.c_str() : a.test.c_str());
  std::size_t width = 9;
  for (const std::string& c : classes) width = std::max(width, c.size() + 1);
  std::printf("confusion (rows: actual, columns: predicted)\n%*s", static_cast<int>(width), "");
  for (const std::string& c : classes) std::printf("%*s", static_cast<int>(width), c.c_str());
  std::printf("\n");
  for (std::size_t r = 0; r < k; ++r) {
    std::printf("%*s", static_cast<int>(width), classes[r].c_str());
    for (std::size_t c = 0; c < k; ++c) {
      std::printf("%*zu", static_cast<int>(width), confusion[r][c]);
    }
    std::printf("\n");
  }
}

void RunIti(const ItiArgs& a) {
  const std::optional<iti::Metric> metric = iti::ParseMetric(a.metric);
  if (!metric) throw CommandError{"--metric must be ks, gain or gain-ratio", 2};
  if (a.chunk == 0) throw CommandError{"--chunk must be at least 1", 2};
  if ((a.shuffle_seed >= 0 || a.chunk != 1 || a.lazy || a.restructure != "rebuild") &&
      !a.incremental) {
    throw CommandError{"--shuffle, --chunk, --lazy and --restructure go with --incremental", 2};
  }
  const dataset::ReadOptions read{.class_column = a.class_column,
                                  .names_path = a.names,
                                  .kinds = {.numeric = a.numeric, .symbolic = a.symbolic}};
  auto train = dataset::ReadDataset(a.data, read);
  if (!train.ok()) throw UsageError(std::string(train.status().message()));
  if (train->instances.empty()) throw UsageError(a.data + ": no instances");

  const auto t0 = Clock::now();
  iti::Inducer iti = Train(*train, a, *metric);
  const iti::Tree full = iti.Snapshot();
  const iti::Tree tree = a.prune ? iti::VirtuallyPrune(full) : full;
  const double train_ms = MillisSince(t0);
  const iti::MemoryUsage mem = iti.Memory();

  // Said even with --quiet: where the limit binds, the tree is not ITI's.
  if (const std::size_t cut_short = full.ImpureLeavesAt(a.max_depth); cut_short > 0) {
    std::fprintf(stderr,
                 "oldexctl: the tree reached the depth limit (--max-depth %u): %zu %s at depth %u "
                 "%s more than one class, which ITI without the limit may split further\n",
                 a.max_depth, cut_short, cut_short == 1 ? "leaf" : "leaves", a.max_depth,
                 cut_short == 1 ? "holds" : "hold");
  }
  if (!a.quiet) {
    std::printf("%s: %zu instances, %zu attributes, %zu classes\n", a.data.c_str(),
                train->instances.size(), train->schema.num_attributes(),
                train->schema.num_classes());
    std::string mode =
        a.incremental
            ? absl::StrCat(
                  "incremental, chunks of ", a.chunk,
                  a.shuffle_seed >= 0 ? absl::StrCat(", shuffled (seed ", a.shuffle_seed, ")")
                                      : ", file order",
                  a.lazy ? ", lazy" : "", a.restructure == "rebuild" ? "" : ", " + a.restructure)
            : "batch";
    std::printf("tree: %zu tests, %zu leaves, depth %zu (metric %s, %s)\n", full.num_tests(),
                full.num_leaves(), full.depth(), a.metric.c_str(), mode.c_str());
    if (a.prune) {
      const iti::TreeSize view = iti::ViewSize(tree);
      std::printf(
          "pruned view: %zu tests, %zu leaves, depth %zu (MDL virtual pruning; the full tree is "
          "kept and written with its pruned nodes marked)\n",
          view.tests, view.leaves, view.depth);
    }
    std::printf("trained in %.1f ms; memory %.1f MiB (%.0f bytes per instance)\n", train_ms,
                static_cast<double>(mem.total()) / (1 << 20),
                static_cast<double>(mem.total()) / static_cast<double>(train->instances.size()));
    if (a.incremental) {
      const iti::RestructureCounts& c = iti.Counts();
      std::printf(
          "restructuring: %llu test evaluations, %llu transpositions, %llu cut shifts, "
          "%llu test swaps, %llu leaf splits, %llu collapses, %llu subtree rebuilds (%llu after "
          "an abandoned transposition), %llu small subtrees rebuilt; %llu instances under the "
          "rebuilt subtrees, %llu under the %llu parts of them reused; %llu searched\n",
          static_cast<unsigned long long>(c.test_evaluations),
          static_cast<unsigned long long>(c.transpositions),
          static_cast<unsigned long long>(c.cut_shifts),
          static_cast<unsigned long long>(c.test_swaps),
          static_cast<unsigned long long>(c.leaf_splits),
          static_cast<unsigned long long>(c.collapses), static_cast<unsigned long long>(c.rebuilds),
          static_cast<unsigned long long>(c.abandoned_transpositions),
          static_cast<unsigned long long>(c.small_rebuilds),
          static_cast<unsigned long long>(c.rebuilt_instances),
          static_cast<unsigned long long>(c.reused_instances),
          static_cast<unsigned long long>(c.reused_subtrees),
          static_cast<unsigned long long>(c.searched_instances));
    }
  }
  if (!a.tree_out.empty()) {
    WriteTree(tree, {.format = a.format.empty() ? FormatFromPath(a.tree_out) : a.format,
                     .path = a.tree_out,
                     .title = a.data,
                     .legend = true});
  }
  if (!a.test.empty()) {
    auto test = dataset::ReadDataset(a.test, read, &train->schema);
    if (!test.ok()) throw UsageError(std::string(test.status().message()));
    if (test->instances.empty()) throw UsageError(a.test + ": no instances");
    Evaluate(tree, *test, a);
  } else if (a.predictions) {
    Evaluate(tree, *train, a);
  }
}

}  // namespace

void AddItiCommand(CLI::App& app) {
  auto args = std::make_shared<ItiArgs>();
  CLI::App* cmd = app.add_subcommand(
      "iti",
      "Train an ITI decision tree on DATA (.csv, .data with a C4.5 names file, or .arff), "
      "optionally test it and write the tree.");
  cmd->footer(
      "Examples:\n"
      "  oldexctl iti pima.data --test pima.test\n"
      "  oldexctl iti stream.csv --class label --incremental --chunk 100 --tree-out tree.dot\n"
      "  oldexctl iti train.arff --metric gain-ratio --tree-out tree.svg\n"
      "The incremental tree equals the batch tree; --incremental shows it (and its cost).\n"
      "A CSV column is numeric when all its values are numbers, symbolic when none is; a column\n"
      "with both is an error naming the odd value: fix it, or declare --numeric/--symbolic.\n" +
      std::string(util::kExitCodesHelp));
  cmd->add_option("DATA", args->data, "training data file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--class", args->class_column,
                  "CSV/ARFF: name of the class column (default: the last column)");
  cmd->add_option("--names", args->names,
                  "C4.5: the names file (default: STEM.names or 'names' beside DATA)");
  auto* batch = cmd->add_flag("--batch", args->batch, "build the tree top-down at once (default)");
  auto* inc = cmd->add_flag("--incremental", args->incremental,
                            "add instances one at a time (or --chunk K at a time)");
  batch->excludes(inc);
  cmd->add_option("--shuffle", args->shuffle_seed, "with --incremental: shuffle with this seed")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--chunk", args->chunk,
                  "with --incremental: instances per chunk; the tree is brought up to date "
                  "after each chunk, as an OLDEX iteration does")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000000}))
      ->capture_default_str();
  cmd->add_flag("--lazy", args->lazy, "with --incremental: restructure only when the tree is read");
  cmd->add_option("--restructure", args->restructure,
                  "with --incremental: how a node gets a new best test: rebuild its subtree from "
                  "its instances, transpose (ITI 3.10's pull-up), or adaptive (transpose while "
                  "it costs less than a rebuild); the same tree, different cost")
      ->check(CLI::IsMember({"adaptive", "rebuild", "transpose"}))
      ->capture_default_str();
  cmd->add_option("--metric", args->metric, "ks (ITI 3.10's default), gain or gain-ratio")
      ->check(CLI::IsMember({"ks", "gain", "gain-ratio"}))
      ->capture_default_str();
  cmd->add_option("--max-depth", args->max_depth,
                  "nodes at this depth (the root's is 0) are leaves, pure or not; ITI's tree "
                  "above it (docs/iti.md#depth-limit)")
      ->check(CLI::Range(std::uint32_t{1}, static_cast<std::uint32_t>(iti::kMaxTreeDepth)))
      ->capture_default_str();
  cmd->add_option("--test", args->test, "test data: print accuracy and a confusion matrix")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--predictions", args->predictions,
                "print one CSV line per test row (line, actual, predicted, probability)");
  cmd->add_flag("--prune", args->prune,
                "classify with the virtually pruned view (MDL, docs/iti.md#virtual-pruning): "
                "the full tree is kept, subtrees that do not pay for themselves answer as "
                "leaves; --test and --predictions use the view, --tree-out marks it");
  cmd->add_option("--tree-out", args->tree_out, "write the tree to FILE ('-' for stdout)");
  cmd->add_option("--format", args->format,
                  "tree format: text, json, dot, svg, png (svg/png need Graphviz; default: "
                  "from --tree-out's extension, else text)")
      ->check(CLI::IsMember(kTreeFormats));
  cmd->add_option("--numeric", args->numeric,
                  "CSV: columns that are numeric whatever their values (a non-number is an error)")
      ->delimiter(',');
  cmd->add_option("--symbolic", args->symbolic,
                  "CSV: columns that are symbolic whatever their values (numbers are symbols)")
      ->delimiter(',');
  cmd->add_flag("-q,--quiet", args->quiet, "no summary or progress");
  cmd->callback([args] { RunCommand([&] { RunIti(*args); }); });
}

}  // namespace oldex::oldexctl
