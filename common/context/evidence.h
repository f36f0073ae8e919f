// evidence.h — the evidence OLDEX's default rule (Rule::kEvidence, delimiter.h) reads: a
// context's test-then-train error, iteration by iteration, and a sequential test that says when
// that error has risen.
//
//   ErrorWindow w;
//   for (...) {
//     RiseTest t = w.AddAndTest({errors, examples}, /*delta=*/0.001);
//     if (t.alarm) ...;   // the error after t.split iterations is higher than before, at 1 - delta
//   }
//
// The window holds the iterations of one context since its error last settled.  After each
// iteration the window is split into an earlier part W0 and a later part W1 (the newest 1, 2, 3,
// 4, 6, 8, 12, 16, 24, 32 or 48 iterations: any change point is within a factor 1.5 of one of
// them) and each split is tested with Fisher's exact test, one-sided: under "one error rate
// throughout", how likely is it that W1 holds at least as many of the window's errors as it
// does?  An alarm is raised when the smallest such probability is at most delta / (number of
// splits) — Bonferroni over the splits, so an iteration raises a false alarm with probability at
// most about delta when the error rate did not change (the bound is exact for the splits of one
// window; dropping W0 after a fall, below, depends on the data and loosens it slightly).  The same
// test the other way round (W1 holds significantly fewer errors: the model has learnt) drops W0, as
// ADWIN (Bifet & Gavaldà 2007) drops the part of its window that no longer describes the data; so
// the reference a rise is measured against is the context's settled error, not its learning curve.
// The window keeps at most kMaxIterations iterations (the oldest go first).
//
// Fisher's test is exact for any sample size, which matters here: a robot's iteration is a few
// sequences (nine behaviours, one performance each), where a Hoeffding or Bernstein bound cannot
// see even a jump from 5 % to 50 % error within three iterations.
//
// Thread safety: none (values).
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

namespace oldex::context {

struct IterationErrors {
  std::uint64_t errors = 0;    // examples the model misclassified before it learnt them
  std::uint64_t examples = 0;  // examples classified
  double rate() const { return examples ? static_cast<double>(errors) / examples : 0.0; }
  IterationErrors& operator+=(const IterationErrors& o) {
    errors += o.errors;
    examples += o.examples;
    return *this;
  }
};

// FisherUpperTail: P(X >= x) for X ~ Hypergeometric(`before` + `after` examples of which
// before.errors + after.errors are errors, after.examples drawn), x = after.errors — the
// one-sided p-value of "`after` has a higher error rate than `before`".  1 when either is empty.
double FisherUpperTail(const IterationErrors& before, const IterationErrors& after);
// FisherLowerTail: P(X <= x), the p-value of "`after` has a lower error rate than `before`".
double FisherLowerTail(const IterationErrors& before, const IterationErrors& after);

// RiseTest is one test of a window: the most significant split and what it says.
struct RiseTest {
  bool alarm = false;      // the error rose (p_value <= threshold)
  int split = 0;           // iterations in W0 at the most significant split (0: nothing tested)
  IterationErrors before;  // W0's totals at that split
  IterationErrors after;   // W1's totals
  double p_value = 1;      // of that split
  double threshold = 0;    // delta / splits tested
  double max_rise = 0;     // the largest rise of the error rate over the splits tested (>= 0)
};

class ErrorWindow {
 public:
  static constexpr std::size_t kMaxIterations = 64;

  // AddAndTest appends one iteration's counts (an iteration without examples is ignored) and
  // tests the window (see the header comment).  Without an alarm, a significant fall drops the
  // iterations before it.  REQUIRES: 0 < delta < 1.
  RiseTest AddAndTest(IterationErrors iteration, double delta);
  // KeepFirst keeps the first `n` iterations: at an alarm, what came before the change.
  void KeepFirst(std::size_t n);
  // Append adds an iteration without testing (restoring a saved window).
  void Append(IterationErrors iteration);

  IterationErrors Total() const;
  const std::deque<IterationErrors>& iterations() const { return iterations_; }

  // LaterSizes lists the sizes of W1 tested in a window of k iterations (all below k).
  static std::vector<std::size_t> LaterSizes(std::size_t k);

 private:
  std::deque<IterationErrors> iterations_;
};

}  // namespace oldex::context
