// oldex_rules: OLDEX's rules beside the classic drift detectors on the benchmark streams with
// known change points (docs/oldex.md, "The rules on the benchmark streams").
//
//   build/tests/bench/oldex_rules --seeds 10
//
// Methods: OLDEX with the evidence rule (the default) and with the paper's rule; DDM (Gama et
// al. 2004), ADWIN (Bifet & Gavaldà 2007) and Page–Hinkley, each driving an ITI that restarts on
// an alarm (the new tree learns the alarming iteration, as OLDEX's new context does); and one ITI
// that never restarts.  Every method is tested, then trained, iteration by iteration.  Per
// stream and method, over --seeds seeds: changes detected within 3 iterations, the median delay,
// false alarms per 1,000 examples, contexts (models) opened, C-F1 (streams::ConceptF1) and
// prequential accuracy (examples classified right before they were learnt).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "common/iti/inducer.h"
#include "common/streams/streams.h"

namespace {

using oldex::context::Delimiter;
using oldex::context::DelimiterOptions;
using oldex::context::Example;
using oldex::context::Rule;
namespace iti = oldex::iti;
namespace streams = oldex::streams;

// A detector reads the test-then-train error of each example; Drift() after an iteration asks
// for a restart.
class Detector {
 public:
  virtual ~Detector() = default;
  virtual void Add(bool error) = 0;
  virtual void EndIteration() {}
  virtual bool Drift() const = 0;
};

// DDM: the error rate p and its deviation s = sqrt(p(1-p)/n); drift when p + s reaches
// p_min + 3 s_min (after 30 examples), p_min + s_min being the lowest seen.
class Ddm : public Detector {
 public:
  void Add(bool error) override {
    ++n_;
    p_ += (error - p_) / n_;
    const double s = std::sqrt(p_ * (1 - p_) / n_);
    if (n_ < 30) return;
    if (p_ + s < p_min_ + s_min_) {
      p_min_ = p_;
      s_min_ = s;
    }
    if (p_ + s >= p_min_ + 3 * s_min_) drift_ = true;
  }
  bool Drift() const override { return drift_; }

 private:
  double n_ = 0, p_ = 0;
  double p_min_ = std::numeric_limits<double>::infinity(), s_min_ = 0;
  bool drift_ = false;
};

// Page–Hinkley on the error: m_T = Σ (x_t − mean_t − δ), drift when m_T − min m_t > λ
// (MOA's and River's δ = 0.005 and λ = 50, without their fading factor and 30-example minimum).
class PageHinkley : public Detector {
 public:
  void Add(bool error) override {
    ++n_;
    mean_ += (error - mean_) / n_;
    m_ += error - mean_ - 0.005;
    m_min_ = std::min(m_min_, m_);
    if (m_ - m_min_ > 50) drift_ = true;
  }
  bool Drift() const override { return drift_; }

 private:
  double n_ = 0, mean_ = 0, m_ = 0, m_min_ = 0;
  bool drift_ = false;
};

// ADWIN with its window cut at iteration boundaries: after each iteration every split into an
// older W0 and a newer W1 is checked with ADWIN's bound ε = sqrt(2 σ² ln(2/δ') / m) +
// 2 ln(2/δ') / (3m), m = 1 / (1/n0 + 1/n1), δ' = δ / ln n, δ = 0.002; a cut drops W0, and a cut
// where the error rose is a drift.
class Adwin : public Detector {
 public:
  void Add(bool error) override {
    cur_.first += error;
    cur_.second += 1;
  }
  void EndIteration() override {
    if (cur_.second == 0) return;
    buckets_.push_back(cur_);
    cur_ = {0, 0};
    for (bool cut = true; cut && buckets_.size() > 1;) {
      cut = false;
      double e = 0, n = 0;
      for (const auto& b : buckets_) e += b.first, n += b.second;
      const double mean = e / n, var = mean * (1 - mean);
      const double d = std::log(2 * std::log(n) / 0.002);
      double e0 = 0, n0 = 0;
      for (std::size_t s = 1; s < buckets_.size(); ++s) {
        e0 += buckets_[s - 1].first;
        n0 += buckets_[s - 1].second;
        const double n1 = n - n0, m = 1 / (1 / n0 + 1 / n1);
        const double eps = std::sqrt(2 * var * d / m) + 2 * d / (3 * m);
        const double mu0 = e0 / n0, mu1 = (e - e0) / n1;
        if (std::fabs(mu0 - mu1) > eps) {
          if (mu1 > mu0) drift_ = true;
          buckets_.erase(buckets_.begin(), buckets_.begin() + static_cast<std::ptrdiff_t>(s));
          cut = true;
          break;
        }
      }
    }
  }
  bool Drift() const override { return drift_; }

 private:
  std::vector<std::pair<double, double>> buckets_;  // (errors, examples) per iteration
  std::pair<double, double> cur_{0, 0};
  bool drift_ = false;
};

// One method's run over one stream: per chunk, the model (context) that learnt it; the chunks
// with an alarm; prequential counts.
struct RunResult {
  std::vector<int> context_at, alarms;
  int contexts = 0;
  std::uint64_t right = 0, tested = 0;
};

std::vector<std::vector<const Example*>> Chunks(const streams::Stream& s) {
  std::vector<std::vector<const Example*>> out(static_cast<std::size_t>(s.chunks));
  for (const streams::StreamExample& x : s.examples) {
    out[static_cast<std::size_t>(x.chunk)].push_back(&x.example);
  }
  return out;
}

RunResult RunOldex(const streams::Stream& s, const DelimiterOptions& options) {
  RunResult r;
  Delimiter d(options);
  for (const auto& chunk : Chunks(s)) {
    for (const Example* e : chunk) {
      if (auto p = d.Classify(*e); p.ok()) {
        ++r.tested;
        r.right += p->label == e->label;
      }
    }
    for (const Example* e : chunk) (void)d.Observe(*e);
    for (const auto& ev : d.EndIteration()) {
      if (ev.kind == oldex::context::EventKind::kDrift ||
          (ev.kind == oldex::context::EventKind::kRecurrence && ev.evidence)) {
        r.alarms.push_back(ev.iteration - 1);
      }
    }
    r.context_at.push_back(d.current_context());
  }
  r.contexts = static_cast<int>(d.contexts().size());
  return r;
}

// The stream's schema: attributes in column order, numeric or symbolic by their first value.
iti::Schema SchemaOf(const streams::Stream& s) {
  std::vector<iti::Attribute> attributes;
  for (const std::string& name : s.attributes) {
    bool symbolic = false;
    for (const streams::StreamExample& x : s.examples) {
      auto it = x.example.values.find(name);
      if (it == x.example.values.end()) continue;
      symbolic = std::holds_alternative<std::string>(it->second);
      break;
    }
    attributes.push_back(symbolic ? iti::Attribute::Symbolic(name, {})
                                  : iti::Attribute::Numeric(name));
  }
  std::vector<std::string> classes;
  for (const streams::StreamExample& x : s.examples) {
    if (std::find(classes.begin(), classes.end(), x.example.label) == classes.end()) {
      classes.push_back(x.example.label);
    }
  }
  std::sort(classes.begin(), classes.end());
  return iti::Schema(std::move(attributes), std::move(classes));
}

// ToInstance lays an example out along the model's schema, adding the symbols it lacks.
iti::Instance ToInstance(iti::Inducer& model, const Example& e) {
  for (const auto& [name, value] : e.values) {
    if (const auto* symbol = std::get_if<std::string>(&value)) {
      const auto a = model.schema().AttributeIndex(name);
      if (a && !model.schema().attributes()[*a].SymbolIndex(*symbol)) {
        (void)model.AddSymbol(name, *symbol);
      }
    }
  }
  return oldex::context::InstanceUnder(model.schema(), e);
}

RunResult RunRestarting(const streams::Stream& s,
                        const std::function<std::unique_ptr<Detector>()>& make_detector) {
  RunResult r;
  const iti::Schema schema = SchemaOf(s);
  auto model = std::make_unique<iti::Inducer>(schema);
  std::unique_ptr<Detector> detector = make_detector ? make_detector() : nullptr;
  bool first = true;
  for (const auto& chunk : Chunks(s)) {
    std::vector<iti::Instance> xs;
    for (const Example* e : chunk) xs.push_back(ToInstance(*model, *e));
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
    const int chunk_index = static_cast<int>(r.context_at.size());
    if (detector && detector->Drift()) {
      r.alarms.push_back(chunk_index);
      model = std::make_unique<iti::Inducer>(model->schema());
      detector = make_detector();
      ++r.contexts;
    }
    (void)model->AddBatch(xs);
    r.context_at.push_back(r.contexts);
    first = false;
  }
  ++r.contexts;
  return r;
}

struct Method {
  const char* name;
  std::function<RunResult(const streams::Stream&)> run;
};

struct Named {
  const char* name;
  std::function<streams::Stream(std::uint64_t)> make;
};

double Median(std::vector<int> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2.0;
}

void Study(const Named& n, const Method& m, int seeds) {
  int within3 = 0, changes = 0, false_alarms = 0;
  std::vector<int> delays;
  double contexts = 0, cf1 = 0;
  std::uint64_t right = 0, tested = 0;
  std::size_t examples = 0;
  for (int i = 1; i <= seeds; ++i) {
    const streams::Stream s = n.make(static_cast<std::uint64_t>(i));
    const RunResult r = m.run(s);
    const streams::ChangeScore score = streams::ScoreAlarms(r.alarms, s.changes);
    for (int delay : score.delays) within3 += delay <= 3;
    delays.insert(delays.end(), score.delays.begin(), score.delays.end());
    changes += score.changes;
    false_alarms += score.false_alarms;
    contexts += r.contexts;
    cf1 += streams::ConceptF1(s, r.context_at);
    right += r.right;
    tested += r.tested;
    examples += s.examples.size();
  }
  const double median = Median(delays);
  char median_text[32] = "–";
  if (median >= 0) std::snprintf(median_text, sizeof median_text, "%g", median);
  std::printf("| %s | %s | %d / %d | %s | %.3f | %.1f | %.3f | %.2f %% |\n", n.name, m.name,
              within3, changes, median_text, 1000.0 * false_alarms / static_cast<double>(examples),
              contexts / seeds, cf1 / seeds,
              tested ? 100.0 * static_cast<double>(right) / static_cast<double>(tested) : 0.0);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "OLDEX's rules beside DDM, ADWIN and Page-Hinkley on the benchmark streams (docs/oldex.md)");
  int seeds = 10;
  double confidence = DelimiterOptions{}.confidence;
  bool oldex_only = false;
  app.add_option("--seeds", seeds, "seeds per stream (1, 2, …)")->check(CLI::Range(1, 1000));
  app.add_option("--confidence", confidence, "the evidence rule's confidence")
      ->check(CLI::Range(0.5, 0.999999));
  app.add_flag("--oldex-only", oldex_only, "only OLDEX's two rules");
  CLI11_PARSE(app, argc, argv);
  const std::vector<Named> named = {
      {"AGRAWAL F1 F3 F5 ×2, 5 % noise, 1,500 per concept",
       [](std::uint64_t s) { return streams::Agrawal({.seed = s}); }},
      {"SEA 8 9 7 9.5 ×2, 10 % noise, 1,000 per concept",
       [](std::uint64_t s) {
         return streams::Sea({.seed = s,
                              .thresholds = {8, 9, 7, 9.5, 8, 9, 7, 9.5},
                              .per_concept = 1000,
                              .chunk = 100});
       }},
      {"STAGGER ABCABC, 40 per concept, iterations of 10",
       [](std::uint64_t s) {
         return streams::Stagger({.seed = s, .concepts = "ABCABC", .per_concept = 40, .chunk = 10});
       }},
      {"hyperplane ABCA, gradual, 2,000 per concept",
       [](std::uint64_t s) { return streams::Hyperplane({.seed = s}); }},
      {"RBF ABCA, moving centroids, 2,000 per concept",
       [](std::uint64_t s) { return streams::Rbf({.seed = s}); }},
      {"AGRAWAL F1 only (no change), 9,000",
       [](std::uint64_t s) {
         return streams::Agrawal({.seed = s, .functions = {1}, .per_concept = 9000});
       }},
  };
  std::vector<Method> methods = {
      {"OLDEX evidence",
       [&](const streams::Stream& s) {
         return RunOldex(s, {.rule = Rule::kEvidence, .confidence = confidence});
       }},
      {"OLDEX paper", [](const streams::Stream& s) { return RunOldex(s, {.rule = Rule::kPaper}); }},
  };
  if (!oldex_only) {
    methods.push_back({"DDM + ITI", [](const streams::Stream& s) {
                         return RunRestarting(s, [] { return std::make_unique<Ddm>(); });
                       }});
    methods.push_back({"ADWIN + ITI", [](const streams::Stream& s) {
                         return RunRestarting(s, [] { return std::make_unique<Adwin>(); });
                       }});
    methods.push_back({"Page-Hinkley + ITI", [](const streams::Stream& s) {
                         return RunRestarting(s, [] { return std::make_unique<PageHinkley>(); });
                       }});
    methods.push_back(
        {"ITI, no restarts", [](const streams::Stream& s) { return RunRestarting(s, nullptr); }});
  }
  std::printf("%d seeds; iterations of 100 unless said; evidence at confidence %g\n\n", seeds,
              confidence);
  std::printf(
      "| stream | method | detected within 3 iterations | median delay | false alarms / 1000 | "
      "contexts | C-F1 | prequential accuracy |\n|---|---|---|---|---|---|---|---|\n");
  for (const Named& n : named) {
    for (const Method& m : methods) Study(n, m, seeds);
  }
  return 0;
}
