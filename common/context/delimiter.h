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
//  3. Otherwise the rule decides whether E_t shows a drift (DelimiterOptions::rule):
//     - kEvidence (the default): E_t is first classified by the current context's tree (test,
//       then train) and its errors join the context's ErrorWindow (evidence.h); a drift is a
//       significant rise of that error, at `confidence`.  The stored contexts of the
//       configuration are then tried on E_t: one whose error on E_t is not significantly above
//       the error it had settled at (the same test), and below the failing model's, is re-used
//       (kRecurrence, the lowest error first); otherwise a new context opens.  A context absorbs
//       every rise the test does not call significant: the largest is its `tolerance`.
//     - kPaper (the paper's rule): E_t is added to the current model and the attributes its
//       decision nodes test are compared with those of the tree after t-1.  If they differ (once
//       the context has absorbed `warmup_iterations`), drift changed the tree.
//     Either way the drifting context closes with its tree before E_t (ITI removal restores it
//     exactly) and the next one — new, or re-used — learns E_t.
//  4. The resulting tree is the one compared (kPaper) or tested (kEvidence) next time.
//
// The library keeps, per configuration, the models of the `library_size` most recently used
// contexts (the least recently used goes first; kPaper keeps one, the newest, as the paper
// does); a configuration change re-uses the most recently used context of the configuration.
// The same stream gives the same events and trees whether examples arrive one by one or at
// once, and in any order within an iteration (ITI is order-independent).
//
// Thread safety: none; one thread at a time.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "common/context/context_library.h"
#include "common/context/evidence.h"
#include "common/context/example.h"
#include "common/iti/inducer.h"

namespace oldex::v1 {
class OldexState;
}  // namespace oldex::v1

namespace oldex::context {

enum class EventKind { kStart, kDrift, kConfiguration, kRecurrence };
std::string_view EventKindName(EventKind kind);

// Rule: what a drift is (step 3 of the header comment).
enum class Rule {
  kEvidence,  // the current model's test-then-train error rose significantly (default)
  kPaper,     // the tested attributes changed (paper Algorithm 4)
};
std::string_view RuleName(Rule rule);  // "evidence", "paper"
std::optional<Rule> ParseRule(std::string_view name);

// CompareMode: what "the tests differ" means.
enum class CompareMode {
  kAttributeSet,  // the sets of attributes tested differ (the paper's reading; default)
  kByPosition,    // some node position (path from the root) tests a different attribute
};

struct DelimiterOptions {
  iti::Metric metric = iti::Metric::kKs;
  Rule rule = Rule::kEvidence;
  // kEvidence: the confidence of the error test (1 - the false-alarm probability per iteration).
  double confidence = 0.99;
  // kEvidence: models kept per configuration (kPaper keeps 1).
  int library_size = 8;
  // kPaper: what is compared, and after how many iterations of a context.
  CompareMode compare = CompareMode::kAttributeSet;
  int compare_depth = -1;     // decision nodes down to this depth (root = 0); -1 = all
  int warmup_iterations = 3;  // iterations a context absorbs before its tree is compared
  int missing_patience = 1;   // iterations a source may be absent before it counts as lost
};

// Evidence is what the error test saw when it declared a drift (Rule::kEvidence).
struct Evidence {
  IterationErrors before;    // the context's errors before the change (W0)
  IterationErrors after;     // since the change, up to and including this iteration (W1)
  int iterations_after = 0;  // iterations in W1
  double p_value = 1;        // Fisher's one-sided p-value of the rise
  double threshold = 0;      // the alarm's threshold: (1 - confidence) / splits tested
  // A recurrence: the re-used context's error on this iteration and the error it had settled at.
  IterationErrors reused_now, reused_settled;
};

// ContextEvent is one decision, with its reason.
struct ContextEvent {
  int iteration = 0;
  EventKind kind = EventKind::kStart;
  int from_context = -1;  // -1 for kStart
  int to_context = 0;
  std::vector<std::string> removed, added;  // attributes (configuration changes)
  // Drift: what was compared (kPaper), or the attributes the virtually pruned trees before and
  // after test (kEvidence).
  std::vector<std::string> old_tests, new_tests;
  std::optional<Evidence> evidence;  // drift and recurrence by error (kEvidence)
};

struct Span {
  int first = 0, last = 0;  // iterations, inclusive
};

// ContextInfo is what is known of a context besides its final tree; Context adds the tree.
struct ContextInfo {
  int id = 0;
  Configuration configuration;
  std::vector<Span> spans;  // more than one when a configuration recurs
  EventKind reason = EventKind::kStart;
  int derived_from = -1;
  std::size_t instances = 0;  // instances in its model (when last current)
  // kEvidence: its test-then-train errors since they settled (the reference a rise is measured
  // against), and the largest rise of the error rate (over the splits tested) it absorbed
  // without a drift.
  ErrorWindow errors;
  double tolerance = 0;
};

// Context is one span of iterations learnt by one model.
struct Context : ContextInfo {
  std::optional<iti::Tree> final_tree;  // set when it closes
};

struct ContextPrediction {
  std::string label;
  int context = 0;
  iti::Prediction prediction;
  // How sure the tree is: the label's share of the leaf's instances, Laplace-corrected
  // ((count + 1) / (instances + classes)), and how many instances the leaf holds.
  double confidence = 0;
  std::uint64_t leaf_instances = 0;
};

// Predict classifies `example` with `tree`, context `context`'s model (InstanceUnder).
ContextPrediction Predict(const iti::Tree& tree, int context, const Example& example);

// ConfigurationOf is the configuration `examples` show: the sources with a present value in any
// of them (after Compensate()).  An iteration's configuration, and the one a sequence is
// classified under, are both this.
Configuration ConfigurationOf(std::span<const Example> examples);

// InstanceUnder lays an example's values out along `schema`'s attributes: an attribute the
// example lacks, or a symbol the schema does not know, is missing (it fails every test).  The
// label is the schema's class of that name, or 0 when it has none.
iti::Instance InstanceUnder(const iti::Schema& schema, const Example& example);

// InstancesGrowingSchema adds to `model`'s schema the classes and the symbols of its symbolic
// attributes that `examples` bring and it lacks (in name order, so the order of examples does
// not matter), then lays each example out under the grown schema (InstanceUnder).
std::vector<iti::Instance> InstancesGrowingSchema(iti::Inducer& model,
                                                  const std::vector<Example>& examples);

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
  // ServingContext is the context that classifies `configuration`: the current one for the
  // current configuration, else the most recently used stored one; nullopt if none.
  std::optional<int> ServingContext(const Configuration& configuration) const;
  // ServingContexts: ServingContext of every configuration some context has.
  std::map<Configuration, int> ServingContexts() const;
  const std::vector<ContextEvent>& events() const { return events_; }
  // frames are every observed attribute by source and frame, what Compensate() follows.
  const Frames& frames() const { return frames_; }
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

  void EnsureAttributes(iti::Inducer& model, const Configuration& configuration);
  std::vector<std::string> AttributesOf(const Configuration& configuration) const;
  std::vector<std::string> Compared(const iti::Tree& tree) const;
  int Open(EventKind reason, int derived_from, const Configuration& configuration);
  void Close(int context, iti::Tree final_tree);
  ContextEvent ChangeConfiguration(Configuration next, std::vector<Example> examples);
  std::optional<ContextEvent> AddAndCompare(std::vector<Example> examples);
  std::optional<ContextEvent> TestThenTrain(std::vector<Example> examples);
  // Drift closes the current context with its tree before E_t (`examples`, laid out as `xs` for
  // the current model, added to it already or not: `trained`) and moves to `next` (a re-used
  // context, learning `examples` along its own schema) or a fresh one learning `xs`.
  ContextEvent Drift(ContextEvent ev, const std::vector<Example>& examples,
                     const std::vector<iti::Instance>& xs, bool trained, std::optional<int> next);

  DelimiterOptions options_;
  int iteration_ = 0;
  std::vector<Example> pending_;
  std::map<std::string, bool> symbolic_;  // attribute -> is symbolic (fixed at first sight)
  Frames frames_;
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
