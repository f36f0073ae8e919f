#include "common/experiments/sensitivity_study.h"

#include <algorithm>
#include <set>

#include "common/context/sequence_example.h"
#include "common/util/parallel.h"

namespace oldex::experiments {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

}  // namespace

std::vector<Variant> ComparisonVariants() {
  using context::CompareMode;
  auto v = [](std::string name, CompareMode mode, int depth, int warmup) {
    return Variant{std::move(name),
                   {.rule = context::Rule::kPaper,
                    .compare = mode,
                    .compare_depth = depth,
                    .warmup_iterations = warmup}};
  };
  return {
      v("set, all nodes (paper)", CompareMode::kAttributeSet, -1, 1),
      v("set, all nodes, warm-up 3", CompareMode::kAttributeSet, -1, 3),
      v("set, depth <= 2", CompareMode::kAttributeSet, 2, 1),
      v("set, depth <= 1", CompareMode::kAttributeSet, 1, 1),
      v("set, depth <= 1, warm-up 3", CompareMode::kAttributeSet, 1, 3),
      v("set, root only", CompareMode::kAttributeSet, 0, 1),
      v("position, depth <= 2", CompareMode::kByPosition, 2, 1),
      v("position, depth <= 1", CompareMode::kByPosition, 1, 1),
      Variant{"evidence: error test", {}},
  };
}

RobotDriftResult RobotDrift(const Variant& variant, const std::vector<std::string>& behaviors,
                            double drift_scale, std::uint64_t base_seed, int seeds) {
  struct Run {
    int delimiters = 0;
    int first = -1;
  };
  const std::vector<Run> runs = util::ParallelMap(seeds, [&](int i) {
    context::Delimiter oldex(variant.options);
    const auto data = experiments::Simulate({.seed = base_seed + static_cast<std::uint64_t>(i),
                                             .drift_scale = drift_scale,
                                             .behaviors = behaviors});
    Run run;
    for (const context::ContextEvent& e : experiments::DelimitRepetitions(data, oldex)) {
      if (e.kind != context::EventKind::kDrift) continue;
      if (run.delimiters++ == 0) run.first = e.iteration - 1;  // repetitions count from 0
    }
    return run;
  });
  RobotDriftResult r;
  std::vector<double> first;
  int delimiters = 0;
  for (const Run& run : runs) {
    delimiters += run.delimiters;
    if (run.first >= 0) first.push_back(run.first);
  }
  r.runs_with_drift = static_cast<double>(first.size()) / seeds;
  r.mean_delimiters = static_cast<double>(delimiters) / seeds;
  r.median_first = Median(first);
  return r;
}

ConfigurationResult ConfigurationStudy(experiments::Broken broken, int break_at, int patience,
                                       std::uint64_t base_seed, int seeds) {
  struct Run {
    int matched = 0, repetitions = 0, configurations = 0, recurrences = 0, first = -1;
  };
  const std::vector<Run> runs = util::ParallelMap(seeds, [&](int i) {
    const auto data = experiments::Simulate({.seed = base_seed + static_cast<std::uint64_t>(i),
                                             .break_at = break_at,
                                             .broken = broken});
    context::Delimiter oldex({.rule = context::Rule::kPaper, .missing_patience = patience});
    Run run;
    std::size_t at = 0;
    while (at < data.size()) {
      const int repetition = data[at].sequence.iteration;
      std::set<std::string> joints;
      for (; at < data.size() && data[at].sequence.iteration == repetition; ++at) {
        joints.insert(data[at].sequence.joints.begin(), data[at].sequence.joints.end());
        (void)oldex.Observe(context::ToExample(data[at].sequence));
      }
      for (const context::ContextEvent& e : oldex.EndIteration()) {
        if (e.kind == context::EventKind::kConfiguration) ++run.configurations;
        if (e.kind == context::EventKind::kRecurrence) ++run.recurrences;
        const bool configuration = e.kind == context::EventKind::kConfiguration ||
                                   e.kind == context::EventKind::kRecurrence;
        if (configuration && run.first < 0) run.first = repetition;
      }
      const auto& configuration =
          oldex.contexts()[static_cast<std::size_t>(oldex.current_context())].configuration;
      run.matched +=
          std::equal(configuration.begin(), configuration.end(), joints.begin(), joints.end());
      ++run.repetitions;
    }
    return run;
  });
  ConfigurationResult r;
  std::vector<double> first;
  int matched = 0, repetitions = 0;
  for (const Run& run : runs) {
    matched += run.matched;
    repetitions += run.repetitions;
    r.configuration_events += run.configurations;
    r.recurrences += run.recurrences;
    if (run.first >= 0) first.push_back(run.first);
  }
  r.matched = repetitions ? static_cast<double>(matched) / repetitions : 0;
  r.configuration_events /= seeds;
  r.recurrences /= seeds;
  r.median_first = Median(first);
  return r;
}

StreamResult StudyStream(const std::function<experiments::Stream(std::uint64_t)>& make,
                         const Variant& variant, std::uint64_t base_seed, int seeds) {
  struct Run {
    experiments::ChangeScore score;
    experiments::ReuseScore reuse;
    std::size_t examples = 0;
  };
  const std::vector<Run> runs = util::ParallelMap(seeds, [&](int i) {
    const experiments::Stream s = make(base_seed + static_cast<std::uint64_t>(i));
    context::Delimiter oldex(variant.options);
    const auto events = experiments::Delimit(s, oldex);
    return Run{experiments::ScoreAlarms(experiments::DriftAlarms(events), s.changes),
               experiments::ScoreReuse(s, experiments::ContextPerChunk(events, s.chunks)),
               s.examples.size()};
  });
  StreamResult r;
  std::vector<double> delays;
  std::size_t examples = 0;
  for (const Run& run : runs) {
    ++r.runs;
    r.changes += run.score.changes;
    r.detected += run.score.detected;
    r.missed += run.score.missed;
    r.false_alarms += run.score.false_alarms;
    delays.insert(delays.end(), run.score.delays.begin(), run.score.delays.end());
    r.recurring_blocks += run.reuse.recurring_blocks;
    r.reused += run.reuse.reused;
    examples += run.examples;
  }
  r.median_delay = Median(delays);
  r.false_per_1000 = examples ? 1000.0 * r.false_alarms / static_cast<double>(examples) : 0;
  return r;
}

}  // namespace oldex::experiments
