#include "common/experiments/study.h"

#include <algorithm>
#include <variant>

#include "common/iti/inducer.h"
#include "common/util/parallel.h"

namespace oldex::experiments {
namespace {

std::vector<std::vector<context::Example>> Chunks(const Stream& s) {
  std::vector<std::vector<context::Example>> out(static_cast<std::size_t>(s.chunks));
  for (const StreamExample& x : s.examples) {
    out[static_cast<std::size_t>(x.chunk)].push_back(x.example);
  }
  return out;
}

// SchemaOf: the stream's attributes in column order, numeric or symbolic by their first value;
// classes and symbols join as they arrive (context::InstancesGrowingSchema).
iti::Schema SchemaOf(const Stream& s) {
  std::vector<iti::Attribute> attributes;
  for (const std::string& name : s.attributes) {
    bool symbolic = false;
    for (const StreamExample& x : s.examples) {
      auto it = x.example.values.find(name);
      if (it == x.example.values.end()) continue;
      symbolic = std::holds_alternative<std::string>(it->second);
      break;
    }
    attributes.push_back(symbolic ? iti::Attribute::Symbolic(name, {})
                                  : iti::Attribute::Numeric(name));
  }
  return iti::Schema(std::move(attributes), {});
}

}  // namespace

RunResult RunOldex(const Stream& s, const context::DelimiterOptions& options) {
  RunResult r;
  context::Delimiter d(options);
  for (const auto& chunk : Chunks(s)) {
    for (const context::Example& e : chunk) {
      if (auto p = d.Classify(e); p.ok()) {
        ++r.tested;
        r.right += p->label == e.label;
      }
    }
    for (const context::Example& e : chunk) (void)d.Observe(e);  // generated: valid
    for (const context::ContextEvent& ev : d.EndIteration()) {
      if (ev.kind != context::EventKind::kStart) r.alarms.push_back(ev.iteration - 1);
    }
    r.context_at.push_back(d.current_context());
  }
  r.contexts = static_cast<int>(d.contexts().size());
  return r;
}

RunResult RunRestarting(const Stream& s,
                        const std::function<std::unique_ptr<Detector>()>& make_detector) {
  RunResult r;
  auto model = std::make_unique<iti::Inducer>(SchemaOf(s));
  std::unique_ptr<Detector> detector = make_detector ? make_detector() : nullptr;
  bool first = true;
  for (const auto& chunk : Chunks(s)) {
    const std::vector<iti::Instance> xs = context::InstancesGrowingSchema(*model, chunk);
    if (!first) {
      const iti::Tree tree = model->Snapshot();
      for (const iti::Instance& x : xs) {
        const bool right = tree.Classify(x).label == x.label;
        ++r.tested;
        r.right += right;
        if (detector) detector->Add(!right);
      }
      if (detector) detector->EndIteration();
    }
    if (detector && detector->Drift()) {
      r.alarms.push_back(static_cast<int>(r.context_at.size()));
      model = std::make_unique<iti::Inducer>(model->schema());
      detector = make_detector();
      ++r.contexts;
    }
    (void)model->AddBatch(xs);  // laid out under the model's own schema: valid
    r.context_at.push_back(r.contexts);
    first = false;
  }
  ++r.contexts;
  return r;
}

std::vector<Method> StudyMethods(double confidence, bool oldex_only) {
  std::vector<Method> methods = {
      {"OLDEX evidence",
       [confidence](const Stream& s) {
         return RunOldex(s, {.rule = context::Rule::kEvidence, .confidence = confidence});
       }},
      {"OLDEX paper", [](const Stream& s) { return RunOldex(s, {.rule = context::Rule::kPaper}); }},
  };
  if (oldex_only) return methods;
  auto restarting = [](auto make) {
    return [make](const Stream& s) { return RunRestarting(s, make); };
  };
  methods.push_back({"DDM + ITI", restarting([] { return std::make_unique<Ddm>(); })});
  methods.push_back({"ADWIN + ITI", restarting([] { return std::make_unique<Adwin>(); })});
  methods.push_back(
      {"Page-Hinkley + ITI", restarting([] { return std::make_unique<PageHinkley>(); })});
  methods.push_back({"ITI (no restarts)", [](const Stream& s) { return RunRestarting(s, {}); }});
  return methods;
}

std::vector<NamedStream> StudyStreams() {
  using experiments::Broken;
  return {
      {"AGRAWAL", "functions F1 F3 F5 twice, 1,500 examples each, 5 % label noise",
       [](std::uint64_t s) { return Agrawal({.seed = s}); }},
      {"SEA", "θ = 8 9 7 9.5 twice, 1,000 examples each, 10 % label noise",
       [](std::uint64_t s) {
         return Sea({.seed = s,
                     .thresholds = {8, 9, 7, 9.5, 8, 9, 7, 9.5},
                     .per_concept = 1000,
                     .chunk = 100});
       }},
      {"STAGGER", "A B C A B C, 40 examples each, iterations of 10",
       [](std::uint64_t s) {
         return Stagger({.seed = s, .concepts = "ABCABC", .per_concept = 40, .chunk = 10});
       }},
      {"hyperplane", "A B C A, 2,000 examples each, gradual over 500, 5 % label noise",
       [](std::uint64_t s) { return Hyperplane({.seed = s}); }},
      {"RBF", "A B C A, 2,000 examples each, centroids moving",
       [](std::uint64_t s) { return Rbf({.seed = s}); }},
      {"AGRAWAL (no change)", "function F1 only, 9,000 examples, 5 % label noise",
       [](std::uint64_t s) { return Agrawal({.seed = s, .functions = {1}, .per_concept = 9000}); }},
      {"imitation (3)", "waving, hail_cab, cheer; Table I's drift; 20 repetitions",
       [](std::uint64_t s) {
         return ImitationGame({.seed = s, .behaviors = behavior::kDriftSubset});
       }},
      {"imitation (9)", "nine behaviours; Table I's drift; 20 repetitions",
       [](std::uint64_t s) { return ImitationGame({.seed = s}); }},
      {"elbow lost", "nine behaviours; both robots lose the elbow at repetition 10",
       [](std::uint64_t s) {
         return ImitationGame({.seed = s, .break_at = 10, .broken = Broken::kBoth});
       }},
  };
}

StudyRow Study(const NamedStream& stream, const Method& method, std::uint64_t base_seed,
               int seeds) {
  struct One {
    ChangeScore score;
    RunResult run;
    double concept_f1 = 0;
    std::size_t examples = 0;
  };
  const std::vector<One> runs = util::ParallelMap(seeds, [&](int i) {
    const Stream s = stream.make(base_seed + static_cast<std::uint64_t>(i));
    One one;
    one.run = method.run(s);
    one.score = ScoreAlarms(one.run.alarms, s.changes);
    one.concept_f1 = ConceptF1(s, one.run.context_at);
    one.examples = s.examples.size();
    return one;
  });
  StudyRow row;
  std::vector<double> delays;
  std::uint64_t right = 0, tested = 0;
  std::size_t examples = 0;
  int false_alarms = 0;
  for (const One& one : runs) {
    ++row.runs;
    row.changes += one.score.changes;
    for (int delay : one.score.delays) {
      row.within3 += delay <= 3;
      delays.push_back(delay);
    }
    false_alarms += one.score.false_alarms;
    row.contexts += one.run.contexts;
    row.concept_f1 += one.concept_f1;
    right += one.run.right;
    tested += one.run.tested;
    examples += one.examples;
  }
  row.median_delay = Median(std::move(delays));
  if (row.runs) {
    row.contexts /= row.runs;
    row.concept_f1 /= row.runs;
  }
  row.false_per_1000 = examples ? 1000.0 * false_alarms / static_cast<double>(examples) : 0;
  row.accuracy = tested ? static_cast<double>(right) / static_cast<double>(tested) : 0;
  return row;
}

double Median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

}  // namespace oldex::experiments
