#include "clients/oldexctl/replay_command.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>

#include "absl/strings/str_cat.h"
#include "clients/common/proto_json.h"
#include "clients/oldexctl/command_error.h"
#include "clients/oldexctl/tree_output.h"
#include "common/context/delimiter.h"
#include "common/context/state.h"
#include "common/dataset/dataset.h"
#include "common/iti/prune.h"
#include "nlohmann/json.hpp"
#include "oldex/v1/admin.pb.h"

namespace oldex::oldexctl {

using client::ProtoJson;
using client::ProtoJsonLine;
namespace {

struct ReplayArgs {
  std::string file;
  std::string iteration_column;
  std::string label_column;
  std::string rule{context::RuleName(context::DelimiterOptions{}.rule)};
  double confidence = context::DelimiterOptions{}.confidence;
  int library_size = context::DelimiterOptions{}.library_size;
  int missing_patience = context::DelimiterOptions{}.missing_patience;
  int warmup = context::DelimiterOptions{}.warmup_iterations;
  std::string compare = "set";
  int depth = context::DelimiterOptions{}.compare_depth;
  std::string metric = "ks";
  std::string trees_out;
  bool prune = false;
  std::vector<std::string> ignore;
  dataset::DeclaredKinds kinds;
};

// A stream iteration's name as JSON: a number when it reads as one, else the text.
nlohmann::ordered_json IterationJson(const std::string& text) {
  if (const auto v = dataset::ParseNumber(text)) {
    if (*v == std::floor(*v) && std::fabs(*v) < 9e15) return static_cast<std::int64_t>(*v);
    return *v;
  }
  return text;
}

// An event line: oldex.v1.SessionEvent in protobuf's JSON mapping, the shape `oldexctl events
// -o json` prints, with the stream's name for the iteration in `iteration_name`.
std::string EventLine(const context::ContextEvent& e, const std::string& iteration_name) {
  v1::SessionEvent event;
  *event.mutable_context() = context::ToProto(e);
  event.mutable_context()->set_iteration_name(iteration_name);
  return ProtoJsonLine(event);
}

// MakeTreesDir makes --trees-out's directory before any work, so a bad path costs nothing.
void MakeTreesDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw UsageError(absl::StrCat("--trees-out ", dir, ": cannot make a directory there (",
                                  ec ? ec.message() : "it is a file", ")"));
  }
}

// AttributeColumns: the CSV's attribute columns (all but the iteration, the label and
// --ignore) and whether each is numeric (dataset::IsNumericColumn's rule, as `iti` reads CSV).
struct AttributeColumns {
  std::vector<std::size_t> columns;
  std::vector<bool> numeric;
};

AttributeColumns AttributesOf(const ReplayArgs& a, const dataset::CsvTable& t, std::size_t it_col,
                              std::size_t label_col) {
  AttributeColumns out;
  for (std::size_t c = 0; c < t.header.size(); ++c) {
    if (c == it_col || c == label_col) continue;
    if (std::find(a.ignore.begin(), a.ignore.end(), t.header[c].text) != a.ignore.end()) {
      continue;
    }
    auto is_numeric = dataset::IsNumericColumn(t, c, a.kinds);
    if (!is_numeric.ok()) throw UsageError(std::string(is_numeric.status().message()));
    out.columns.push_back(c);
    out.numeric.push_back(*is_numeric);
  }
  return out;
}

// OptionsOf: OLDEX's options as the flags give them.
context::DelimiterOptions OptionsOf(const ReplayArgs& a) {
  context::DelimiterOptions options;
  options.rule = *context::ParseRule(a.rule);
  options.confidence = a.confidence;
  options.library_size = a.library_size;
  options.missing_patience = a.missing_patience;
  options.warmup_iterations = a.warmup;
  options.compare =
      a.compare == "set" ? context::CompareMode::kAttributeSet : context::CompareMode::kByPosition;
  options.compare_depth = a.depth;
  options.metric = *iti::ParseMetric(a.metric);
  return options;
}

// Feed gives the CSV's rows to `oldex`, an iteration per run of rows with one iteration name,
// and prints each event as it happens; returns the iteration names by OLDEX iteration.
std::vector<std::string> Feed(const dataset::CsvTable& t, std::size_t it_col, std::size_t label_col,
                              const AttributeColumns& attributes, context::Delimiter& oldex) {
  std::vector<std::string> names;            // stream iteration names, by OLDEX iteration (1-based)
  std::map<std::string, std::size_t> ended;  // name -> its first row, for iterations done
  auto print = [&](const std::vector<context::ContextEvent>& events) {
    for (const context::ContextEvent& e : events) {
      std::cout << EventLine(e, names[static_cast<std::size_t>(e.iteration - 1)]) << "\n";
    }
  };
  auto bad_input = [&](std::size_t r, const dataset::CsvCell& cell, const std::string& what) {
    return UsageError(std::string(t.Error(r, cell, what).message()));
  };
  std::size_t first_row = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const std::string& name = row[it_col].text;
    if (dataset::IsMissingText(name)) throw bad_input(r, row[it_col], "the iteration is missing");
    if (names.empty() || name != names.back()) {
      if (!names.empty()) {
        ended[names.back()] = first_row;
        print(oldex.EndIteration());
      }
      if (auto prior = ended.find(name); prior != ended.end()) {
        throw bad_input(
            r, row[it_col],
            absl::StrCat("iteration '", name, "' already ended (it began on line ",
                         t.lines[prior->second], "); rows of one iteration must be together"));
      }
      names.push_back(name);
      first_row = r;
    }
    context::Example e;
    e.label = row[label_col].text;
    if (dataset::IsMissingText(e.label)) throw bad_input(r, row[label_col], "the label is missing");
    for (std::size_t k = 0; k < attributes.columns.size(); ++k) {
      const dataset::CsvCell& cell = row[attributes.columns[k]];
      if (dataset::IsMissingText(cell.text)) continue;
      const std::string& attr = t.header[attributes.columns[k]].text;
      if (attributes.numeric[k]) {
        e.values[attr] = *dataset::ParseNumber(cell.text);
      } else {
        e.values[attr] = cell.text;
      }
    }
    if (const absl::Status s = oldex.Observe(std::move(e)); !s.ok()) {  // OLDEX refuses it
      throw CommandError{std::string(t.Error(r, row[0], std::string(s.message())).message())};
    }
  }
  print(oldex.EndIteration());
  return names;
}

// ContextJson: one context of the summary, its spans in the stream's iteration names.
nlohmann::ordered_json ContextJson(const ReplayArgs& a, const context::Context& c,
                                   const iti::Tree& tree, const std::vector<std::string>& names) {
  nlohmann::ordered_json j;
  j["id"] = c.id;
  j["reason"] = v1::EventKind_Name(context::ToProto(c.reason));  // as the events name it
  j["derived_from"] = c.derived_from;
  j["configuration"] = c.configuration;
  nlohmann::ordered_json spans = nlohmann::ordered_json::array();
  for (const context::Span& s : c.spans) {
    spans.push_back({IterationJson(names[static_cast<std::size_t>(s.first - 1)]),
                     IterationJson(names[static_cast<std::size_t>(s.last - 1)])});
  }
  j["spans"] = spans;
  j["instances"] = c.instances;
  j["open"] = !c.final_tree.has_value();
  if (a.rule == "evidence") {
    const context::IterationErrors settled = c.errors.Total();
    j["settled_error"] = {{"errors", settled.errors}, {"examples", settled.examples}};
    j["tolerance"] = c.tolerance;
  }
  j["tests"] = tree.num_tests();
  std::vector<std::string> tested = tree.TestedAttributes();
  std::sort(tested.begin(), tested.end());
  tested.erase(std::unique(tested.begin(), tested.end()), tested.end());
  j["tested_attributes"] = tested;
  if (a.prune) {
    j["pruned_view"] = {{"tests", iti::ViewSize(tree).tests},
                        {"tested_attributes", iti::ViewTestedAttributeSet(tree)}};
  }
  return j;
}

// WriteContextTrees writes context c's tree to --trees-out as text and DOT.
void WriteContextTrees(const ReplayArgs& a, const context::Context& c, const iti::Tree& tree) {
  const std::string stem = a.trees_out + "/context_" + std::to_string(c.id);
  WriteTree(tree, {.format = "text", .path = stem + ".txt", .legend = true});
  WriteTree(tree, {.format = "dot",
                   .path = stem + ".dot",
                   .title = absl::StrCat("context ", c.id, " (",
                                         std::string(context::EventKindName(c.reason)), ")")});
}

void Run(const ReplayArgs& a) {
  if (!(a.confidence > 0.5 && a.confidence < 1)) {
    throw UsageError(absl::StrCat("--confidence ", a.confidence, ": it must be in (0.5, 1)"));
  }
  if (!a.trees_out.empty()) MakeTreesDir(a.trees_out);
  auto table = dataset::ReadCsvTable(a.file);
  if (!table.ok()) throw UsageError(std::string(table.status().message()));
  const auto it_col = table->Column(a.iteration_column);
  const auto label_col = table->Column(a.label_column);
  if (!it_col) throw UsageError(a.file + ": no column named '" + a.iteration_column + "'");
  if (!label_col) throw UsageError(a.file + ": no column named '" + a.label_column + "'");
  for (const std::string& name : a.ignore) {
    if (!table->Column(name)) throw UsageError(a.file + ": no column named '" + name + "'");
  }
  if (table->rows.empty()) throw UsageError(a.file + ": a header but no rows");
  std::vector<std::size_t> not_attributes = {*it_col, *label_col};
  for (const std::string& name : a.ignore) not_attributes.push_back(*table->Column(name));
  if (auto s = dataset::CheckDeclaredKinds(*table, a.kinds, not_attributes); !s.ok()) {
    throw UsageError(std::string(s.message()));
  }
  const AttributeColumns attributes = AttributesOf(a, *table, *it_col, *label_col);
  context::Delimiter oldex(OptionsOf(a));
  const std::vector<std::string> names = Feed(*table, *it_col, *label_col, attributes, oldex);

  // The summary: every context with its spans (in the stream's iteration names) and reason.
  nlohmann::ordered_json contexts = nlohmann::ordered_json::array();
  for (const context::Context& c : oldex.contexts()) {
    const iti::Tree& full = c.final_tree ? *c.final_tree : oldex.CurrentTree();
    const iti::Tree tree = a.prune ? iti::VirtuallyPrune(full) : full;
    contexts.push_back(ContextJson(a, c, tree, names));
    if (!a.trees_out.empty()) WriteContextTrees(a, c, tree);
  }
  nlohmann::ordered_json summary;
  summary["summary"] = {
      {"iterations", names.size()}, {"events", oldex.events().size()}, {"contexts", contexts}};
  std::cout << summary.dump() << "\n";
}

}  // namespace

void AddReplayCommand(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "Run OLDEX over a CSV stream (an iteration column, a label column, attribute columns; "
      "empty or '?' = missing) and print one JSON line per context event (oldex.v1.SessionEvent, "
      "as `oldexctl events -o json` prints), then a summary.");
  cmd->footer(
      "Rows of one iteration must be together; OLDEX decides when an iteration ends.\n"
      "Attributes named <source>_<NN> (theta3_07) are frames of one source (a joint): a\n"
      "source absent for --missing-patience iterations is a configuration change.\n"
      "Example:\n"
      "  oldexctl replay run.csv --iteration repetition --label behavior --ignore robot,simulated\n"
      "      --trees-out trees/\n"
      "A column is numeric when all its values are numbers, symbolic when none is; a column\n"
      "with both is an error naming the odd value: fix it, or declare --numeric/--symbolic.\n" +
      std::string(util::kExitCodesHelp));
  cmd->add_option("FILE", args->file, "the stream, CSV with a header")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--iteration", args->iteration_column, "the iteration column")->required();
  cmd->add_option("--label", args->label_column, "the label (class) column")->required();
  cmd->add_option("--rule", args->rule,
                  "what a drift is — evidence: the context's test-then-train error rose "
                  "significantly; paper: the tested attributes changed (docs/oldex.md)")
      ->check(CLI::IsMember({"evidence", "paper"}))
      ->capture_default_str();
  cmd->add_option("--confidence", args->confidence,
                  "evidence: the error test's confidence (false alarms per iteration: 1 - it)")
      ->capture_default_str();
  cmd->add_option("--library-size", args->library_size,
                  "evidence: context models kept per configuration for re-use")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--missing-patience", args->missing_patience,
                  "iterations a source may be absent before it counts as lost")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--warmup", args->warmup,
                  "paper: iterations a context absorbs before its tree is compared")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--compare", args->compare,
                  "paper: set compares the sets of tested attributes; position the attribute at "
                  "each node")
      ->check(CLI::IsMember({"set", "position"}))
      ->capture_default_str();
  cmd->add_option("--depth", args->depth,
                  "paper: compare decision nodes down to this depth; -1 = all")
      ->check(CLI::Range(-1, 1000))
      ->capture_default_str();
  cmd->add_option("--metric", args->metric, "ITI's metric: ks, gain or gain-ratio")
      ->check(CLI::IsMember({"ks", "gain", "gain-ratio"}))
      ->capture_default_str();
  cmd->add_option("--ignore", args->ignore, "columns that are not attributes (comma-separated)")
      ->delimiter(',');
  cmd->add_option("--numeric", args->kinds.numeric,
                  "columns that are numeric whatever their values (a non-number is an error)")
      ->delimiter(',');
  cmd->add_option("--symbolic", args->kinds.symbolic,
                  "columns that are symbolic whatever their values (numbers are symbols)")
      ->delimiter(',');
  cmd->add_option("--trees-out", args->trees_out,
                  "write each context's tree to DIR/context_<id>.txt and .dot");
  cmd->add_flag("--prune", args->prune,
                "give each context's virtually pruned view in the summary (pruned_view: its "
                "tests and tested attributes) and mark it in --trees-out (docs/iti.md)");
  cmd->callback([args] { RunCommand([&] { Run(*args); }); });
}

}  // namespace oldex::oldexctl
