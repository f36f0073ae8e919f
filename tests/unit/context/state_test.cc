// OLDEX's saved state (common/context/state.h): a delimiter restored from SaveState — at any
// iteration boundary or in the middle of an iteration, after drift, configuration changes and
// recurrences, numeric or symbolic — continues exactly as the original: the same events, the
// same current tree after every iteration, the same closed contexts.  A corrupt state is
// refused with INVALID_ARGUMENT, never half-restored.
#include "common/context/state.h"

#include <gtest/gtest.h>

#include "common/context/sequence_example.h"
#include "common/experiments/simulator.h"
#include "common/experiments/streams.h"
#include "common/iti/tree_proto.h"

namespace oldex::context {
namespace {

using Iterations = std::vector<std::vector<Example>>;

Iterations FromStream(const experiments::Stream& s) {
  Iterations out(static_cast<std::size_t>(s.chunks));
  for (const experiments::StreamExample& e : s.examples) {
    out[static_cast<std::size_t>(e.chunk)].push_back(e.example);
  }
  return out;
}

// The paper's imitation game: two robots, one losing its elbow at repetition 10, so the
// configuration alternates (configuration changes, then recurrences) while error drifts.
Iterations ImitationGame(experiments::Broken broken = experiments::Broken::kOne) {
  Iterations out(20);
  for (const experiments::SimulatedSequence& s : experiments::Simulate(
           {.seed = 3, .instances_per_behavior = 3, .break_at = 10, .broken = broken})) {
    out[static_cast<std::size_t>(s.sequence.iteration)].push_back(context::ToExample(s.sequence));
  }
  return out;
}

std::string Bytes(const iti::Tree& t) { return iti::ToProto(t).SerializeAsString(); }

// Restored round-trips the state through its serialised bytes, as the server stores it.
Delimiter Restored(const Delimiter& d, const DelimiterOptions& options) {
  v1::OldexState parsed;
  EXPECT_TRUE(parsed.ParseFromString(SaveState(d).SerializeAsString()));
  auto back = RestoreState(options, parsed);
  EXPECT_TRUE(back.ok()) << back.status();
  return back.ok() ? *std::move(back) : Delimiter(options);
}

// Every split point: the first `t` iterations (plus `half` of iteration t's examples) go to
// the original, which is saved and restored; the rest go to both.
void ExpectRestoreAnywhere(const Iterations& stream, const DelimiterOptions& options) {
  for (std::size_t t = 0; t < stream.size(); ++t) {
    for (bool half : {false, true}) {
      SCOPED_TRACE(testing::Message() << "split at iteration " << t << (half ? " (middle)" : ""));
      Delimiter original(options);
      for (std::size_t i = 0; i < t; ++i) {
        for (const Example& e : stream[i]) ASSERT_TRUE(original.Observe(e).ok());
        original.EndIteration();
      }
      std::size_t from = 0;
      if (half) {
        from = stream[t].size() / 2;
        for (std::size_t k = 0; k < from; ++k) ASSERT_TRUE(original.Observe(stream[t][k]).ok());
      }
      Delimiter restored = Restored(original, options);
      for (std::size_t i = t; i < stream.size(); ++i) {
        for (std::size_t k = i == t ? from : 0; k < stream[i].size(); ++k) {
          ASSERT_TRUE(original.Observe(stream[i][k]).ok());
          ASSERT_TRUE(restored.Observe(stream[i][k]).ok());
        }
        const auto a = original.EndIteration(), b = restored.EndIteration();
        ASSERT_EQ(a.size(), b.size()) << "iteration " << i + 1;
        for (std::size_t k = 0; k < a.size(); ++k) {
          EXPECT_EQ(ToProto(a[k]).SerializeAsString(), ToProto(b[k]).SerializeAsString());
        }
        ASSERT_EQ(Bytes(original.CurrentTree()), Bytes(restored.CurrentTree()))
            << "iteration " << i + 1;
      }
      ASSERT_EQ(original.contexts().size(), restored.contexts().size());
      EXPECT_EQ(SaveState(original).SerializeAsString(), SaveState(restored).SerializeAsString());
    }
  }
}

std::set<EventKind> KindsOf(const Iterations& stream, const DelimiterOptions& options) {
  Delimiter d(options);
  for (const auto& xs : stream) {
    for (const Example& e : xs) EXPECT_TRUE(d.Observe(e).ok());
    d.EndIteration();
  }
  std::set<EventKind> kinds;
  for (const ContextEvent& e : d.events()) kinds.insert(e.kind);
  return kinds;
}

TEST(State, ImitationGameContinuesIdenticallyFromAnyPoint) {
  const Iterations stream = ImitationGame();
  // Under the paper's rule the stream exercises what the state must carry: drift,
  // configuration, recurrence.
  ASSERT_EQ(KindsOf(stream, {.rule = Rule::kPaper}),
            (std::set<EventKind>{EventKind::kStart, EventKind::kDrift, EventKind::kConfiguration,
                                 EventKind::kRecurrence}));
  ExpectRestoreAnywhere(stream, {.rule = Rule::kPaper});
  // The evidence rule carries error windows as well.
  ASSERT_EQ(KindsOf(stream, {}), (std::set<EventKind>{EventKind::kStart, EventKind::kConfiguration,
                                                      EventKind::kRecurrence}));
  ExpectRestoreAnywhere(stream, {});
}

TEST(State, AJointMissingForLessThanThePatienceIsRemembered) {
  // Both robots lose the elbow at repetition 10; with patience 2 it counts as lost only after
  // the second iteration without it, so a split between the two must carry the count.
  const Iterations stream = ImitationGame(experiments::Broken::kBoth);
  Delimiter d({.missing_patience = 2});
  for (const auto& xs : stream) {
    for (const Example& e : xs) ASSERT_TRUE(d.Observe(e).ok());
    d.EndIteration();
  }
  ASSERT_TRUE(std::any_of(d.events().begin(), d.events().end(), [](const ContextEvent& e) {
    return e.kind == EventKind::kConfiguration && e.iteration == 12;
  }));
  ExpectRestoreAnywhere(stream, {.missing_patience = 2});
}

TEST(State, SymbolicStreamWithDriftContinuesIdentically) {
  ExpectRestoreAnywhere(FromStream(experiments::Stagger(
                            {.seed = 5, .concepts = "ABCA", .per_concept = 80, .chunk = 40})),
                        {.rule = Rule::kPaper, .warmup_iterations = 1});
}

// STAGGER's recurring concepts: drifts by evidence, and recurrences to drift contexts whose
// error windows and library order the state must carry.
TEST(State, RecurringDriftContextsContinueIdentically) {
  const Iterations stream = FromStream(
      experiments::Stagger({.seed = 2, .concepts = "ABCABC", .per_concept = 80, .chunk = 20}));
  Delimiter d;
  for (const auto& xs : stream) {
    for (const Example& e : xs) ASSERT_TRUE(d.Observe(e).ok());
    d.EndIteration();
  }
  ASSERT_TRUE(std::any_of(d.events().begin(), d.events().end(), [](const ContextEvent& e) {
    return e.kind == EventKind::kRecurrence && e.evidence;
  }));
  ExpectRestoreAnywhere(stream, {});
  ExpectRestoreAnywhere(stream, {.library_size = 1});
}

TEST(State, OtherOptionsContinueIdentically) {
  ExpectRestoreAnywhere(FromStream(experiments::Sea(
                            {.seed = 2, .thresholds = {8, 9.5}, .per_concept = 400, .chunk = 100})),
                        {.metric = iti::Metric::kGainRatio,
                         .rule = Rule::kPaper,
                         .compare = CompareMode::kByPosition,
                         .compare_depth = 1,
                         .warmup_iterations = 2});
}

TEST(State, AnEmptyDelimiterRestoresEmpty) {
  Delimiter d = Restored(Delimiter(), {});
  EXPECT_EQ(d.current_context(), -1);
  EXPECT_EQ(d.iteration(), 0);
  EXPECT_TRUE(d.contexts().empty());
}

TEST(State, CorruptStatesAreRefusedNamingThePart) {
  Delimiter d({.rule = Rule::kPaper});
  for (const auto& xs : ImitationGame()) {
    for (const Example& e : xs) ASSERT_TRUE(d.Observe(e).ok());
    d.EndIteration();
  }
  const v1::OldexState good = SaveState(d);
  ASSERT_GE(good.models_size(), 1);
  ASSERT_GE(good.contexts_size(), 2);
  struct Case {
    const char* name;
    std::function<void(v1::OldexState&)> damage;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"negative iteration", [](v1::OldexState& m) { m.set_iteration(-1); }, "iteration"},
      {"context id out of order", [](v1::OldexState& m) { m.mutable_contexts(1)->set_id(7); },
       "contexts[1]"},
      {"derived from the future",
       [](v1::OldexState& m) { m.mutable_contexts(1)->set_derived_from(5); }, "contexts[1]"},
      {"model of no context", [](v1::OldexState& m) { m.mutable_models(0)->set_context(999); },
       "models[0]"},
      {"values missing",
       [](v1::OldexState& m) { m.mutable_models(0)->mutable_values()->RemoveLast(); }, "models[0]"},
      {"label out of range", [](v1::OldexState& m) { m.mutable_models(0)->set_labels(0, 1000); },
       "models[0]"},
      {"current context closed",
       [](v1::OldexState& m) {
         const int c = m.current_context();
         *m.mutable_contexts(c)->mutable_final_tree() = m.contexts(0).final_tree();
       },
       "current_context"},
      {"current context unknown", [](v1::OldexState& m) { m.set_current_context(99); },
       "current_context"},
      {"event of no context", [](v1::OldexState& m) { m.mutable_events(0)->set_to_context(99); },
       "events[0]"},
      {"unknown event kind",
       [](v1::OldexState& m) { m.mutable_events(0)->set_kind(static_cast<v1::EventKind>(42)); },
       "events[0]"},
      {"tree with a bad child",
       [](v1::OldexState& m) {
         for (auto& c : *m.mutable_contexts()) {
           if (c.has_final_tree() && c.final_tree().nodes_size() > 1) {
             c.mutable_final_tree()->mutable_nodes(0)->set_left(10000);
             return;
           }
         }
       },
       "contexts["},
      {"more errors than examples",
       [](v1::OldexState& m) {
         v1::ErrorCount* e = m.mutable_contexts(1)->add_errors();
         e->set_errors(5);
         e->set_examples(2);
       },
       "contexts[1]"},
      {"tolerance above 1", [](v1::OldexState& m) { m.mutable_contexts(1)->set_tolerance(2); },
       "contexts[1]"},
      {"two models of a configuration in a library of one",
       [](v1::OldexState& m) {
         v1::ModelRecord copy = m.models(0);
         copy.set_context(copy.context() == 0 ? 1 : 0);
         *m.add_models() = copy;
       },
       "models["},
      {"frame attribute without a type",
       [](v1::OldexState& m) { m.mutable_frames(0)->add_attributes("ghost_01"); }, "frames"},
  };
  for (const Case& c : cases) {
    v1::OldexState bad = good;
    c.damage(bad);
    auto r = RestoreState({.rule = Rule::kPaper}, bad);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_NE(r.status().message().find(c.expect), std::string::npos)
        << c.name << ": " << r.status().message();
  }
}

}  // namespace
}  // namespace oldex::context
