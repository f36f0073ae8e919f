// detectors.h — the classic drift detectors the study sets OLDEX beside (docs/oldex.md, "The
// study"): each reads a model's test-then-train errors and says when to restart the model.
//
//   Ddm ddm;
//   for (bool wrong : errors) ddm.Add(wrong);
//   ddm.EndIteration();
//   if (ddm.Drift()) { /* restart the model, and the detector */ }
//
// A detector's alarm is final: Drift() stays true; the caller replaces the detector with a new
// one when it restarts its model.
#pragma once

#include <limits>
#include <utility>
#include <vector>

namespace oldex::experiments {

class Detector {
 public:
  virtual ~Detector() = default;
  // Add reads one example's error (true: the model got it wrong).
  virtual void Add(bool error) = 0;
  // EndIteration closes an iteration (a chunk of the stream).
  virtual void EndIteration() {}
  virtual bool Drift() const = 0;
};

// Ddm (Gama et al. 2004): the error rate p and its deviation s = sqrt(p(1-p)/n); a drift when
// p + s exceeds p_min + 3 s_min after 30 examples, p_min + s_min being the lowest seen (the
// rules of MOA's DriftDetectionMethod).
class Ddm : public Detector {
 public:
  void Add(bool error) override;
  bool Drift() const override { return drift_; }

 private:
  double n_ = 0, p_ = 0;
  double p_min_ = std::numeric_limits<double>::infinity(), s_min_ = 0;
  bool drift_ = false;
};

// PageHinkley on the error: m_T = Σ (x_t − mean_t − δ); a drift when m_T − min m_t > λ, with
// MOA's and River's δ = 0.005 and λ = 50 (without their fading factor and 30-example minimum).
class PageHinkley : public Detector {
 public:
  void Add(bool error) override;
  bool Drift() const override { return drift_; }

 private:
  double n_ = 0, mean_ = 0, m_ = 0, m_min_ = 0;
  bool drift_ = false;
};

// Adwin (Bifet & Gavaldà 2007) with its window cut at iteration boundaries: after each
// iteration every split into an older W0 and a newer W1 is checked with ADWIN's bound
// ε = sqrt(2 σ² ln(2/δ') / m) + 2 ln(2/δ') / (3m), m = 1 / (1/n0 + 1/n1), δ' = δ / ln n,
// δ = 0.002; a cut drops W0, and a cut where the error rose is a drift.
class Adwin : public Detector {
 public:
  void Add(bool error) override;
  void EndIteration() override;
  bool Drift() const override { return drift_; }

 private:
  // Cut drops the oldest iterations when a split's means differ by more than ε; true if it cut.
  bool Cut();

  std::vector<std::pair<double, double>> buckets_;  // (errors, examples) per iteration
  std::pair<double, double> current_{0, 0};
  bool drift_ = false;
};

}  // namespace oldex::experiments
