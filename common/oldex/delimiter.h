// delimiter.h — OLDEX, the on-line delimiter for context (paper Algorithm 4, made precise in
// this comment; overview in docs/architecture.md#the-oldex-rule).
//
//   Delimiter oldex;                              // documented defaults
//   for (const Example& e : iteration) oldex.Observe(e);
//   auto events = oldex.EndIteration();           // start, drift, configuration, recurrence
//   oldex.contexts();                             // every context with its span and reason
//
// At the end of iteration t, with that iteration's examples E_t:
//  1. Missing frames between present frames of a source are interpolated (Compensate()).
//  2. A source of the current configuration absent for `missing_patience` iterations, or a new
//     source, is a configuration change: the current context closes with its tree as it was
//     (iterations up to t-1); a stored context with the new configuration becomes current
//     (recurrence), or a new one is derived from the current model — attributes of removed
//     sources and every test on them deleted, attributes of added sources appended, old
//     instances kept (paper §3.3.3 a/b).  E_t is added to it.
//  3. Otherwise E_t is added to the current model and the attributes its decision nodes test are
//     compared with those of the tree after t-1.  If they differ (once the context has absorbed
//     `warmup_iterations`), drift changed the tree: the context closes with the tree before E_t
//     (ITI removal restores it exactly) and a new context is trained on E_t alone.
//  4. The resulting tree is the one compared next time.
// The same stream gives the same events and trees whether examples arrive one by one or at
// once, and in any order within an iteration (ITI is order-independent).
//
// Thread safety: none; one thread at a time.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "common/iti/inducer.h"
#include "common/oldex/context_library.h"
#include "common/oldex/example.h"

namespace oldex::v1 {
class OldexState;
}  // namespace oldex::v1

namespace oldex::context {

enum class EventKind { kStart, kDrift, kConfiguration, kRecurrence };
std::string_view EventKindName(EventKind kind);

// CompareMode: what "the tests differ" means.
enum class CompareMode {
  kAttributeSet,  // the sets of attributes tested differ (the paper's reading; default)
  kByPosition,    // some node position (path from the root) tests a different attribute
};

struct DelimiterOptions {
  iti::Metric metric = iti::Metric::kKs;
  CompareMode compare = CompareMode::kAttributeSet;
  int compare_depth = -1;     // decision nodes down to this depth (root = 0); -1 = all
  int warmup_iterations = 3;  // iterations a context absorbs before its tree is compared
  int missing_patience = 1;   // iterations a source may be absent before it counts as lost
};

// ContextEvent is one decision, with its reason.
struct ContextEvent {
  int iteration = 0;
  EventKind kind = EventKind::kStart;
  int from_context = -1;  // -1 for kStart
  int to_context = 0;
  std::vector<std::string> removed, added;        // attributes (configuration changes)
  std::vector<std::string> old_tests, new_tests;  // what was compared (drift)
};

struct Span {
  int first = 0, last = 0;  // iterations, inclusive
};

// Context is one span of iterations learnt by one model.
struct Context {
  int id = 0;
  Configuration configuration;
  std::vector<Span> spans;  // more than one when a configuration recurs
  EventKind reason = EventKind::kStart;
  int derived_from = -1;
  std::size_t instances = 0;            // instances in its model (when last current)
  std::optional<iti::Tree> final_tree;  // set when it closes
};

struct ContextPrediction {
  std::string label;
  int context = 0;
  iti::Prediction prediction;
};

// InstanceUnder lays an example's values out along `schema`'s attributes: an attribute the
// example lacks, or a symbol the schema does not know, is missing (it fails every test).  The
// label is the schema's class of that name, or 0 when it has none.
iti::Instance InstanceUnder(const iti::Schema& schema, const Example& example);

class Delimiter {
 public:
  explicit Delimiter(DelimiterOptions options = {});

  // Observe adds an example to the current iteration.
  // Errors: INVALID_ARGUMENT for an empty label or a value whose type (number or symbol)
  // differs from the one that attribute had before; nothing is kept then.
  absl::Status Observe(Example example);
  // EndIteration decides on the iteration's examples (see the header comment) and returns the
  // events it caused: none, or one.  An iteration without examples only counts.
  std::vector<ContextEvent> EndIteration();

  int iteration() const { return iteration_; }  // iterations ended so far
  const std::vector<Context>& contexts() const { return contexts_; }
  int current_context() const { return current_; }  // -1 before the first iteration
  const std::vector<ContextEvent>& events() const { return events_; }
  // CurrentTree is the current context's tree after the last iteration (empty tree before any).
  const iti::Tree& CurrentTree() const { return old_tree_; }
  // Classify routes an example through the current context's tree.
  // Errors: FAILED_PRECONDITION before the first iteration.
  absl::StatusOr<ContextPrediction> Classify(const Example& example) const;

 private:
  // state.h: the whole state as a message, and back.
  friend v1::OldexState SaveState(const Delimiter& delimiter);
  friend absl::StatusOr<Delimiter> RestoreState(const DelimiterOptions& options,
                                                const v1::OldexState& state);

  std::vector<iti::Instance> ToInstances(iti::Inducer& model, const std::vector<Example>& xs);
  void EnsureAttributes(iti::Inducer& model, const Configuration& configuration);
  std::vector<std::string> AttributesOf(const Configuration& configuration) const;
  std::vector<std::string> Compared(const iti::Tree& tree) const;
  int Open(EventKind reason, int derived_from, const Configuration& configuration);
  void Close(int context, iti::Tree final_tree);
  ContextEvent ChangeConfiguration(Configuration next, std::vector<Example> examples);
  std::optional<ContextEvent> AddAndCompare(std::vector<Example> examples);

  DelimiterOptions options_;
  int iteration_ = 0;
  std::vector<Example> pending_;
  std::map<std::string, bool> symbolic_;  // attribute -> is symbolic (fixed at first sight)
  std::map<std::string, std::vector<std::string>> frames_;  // source -> attributes by frame
  std::vector<Context> contexts_;
  std::vector<ContextEvent> events_;
  ContextLibrary library_;
  int current_ = -1;
  Configuration configuration_;
  std::map<std::string, int> absent_for_;  // source -> iterations without data
  int iterations_in_context_ = 0;
  iti::Tree old_tree_;
};

}  // namespace oldex::context
