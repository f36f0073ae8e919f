#include "common/context/evidence.h"

#include <algorithm>
#include <cmath>

namespace oldex::context {
namespace {

// LogGamma is lgamma without glibc's global sign (lgamma writes `signgam`: a data race when two
// sessions train at once).
double LogGamma(double x) {
  int sign = 0;
  return lgamma_r(x, &sign);
}

double LogChoose(double n, double k) {
  return LogGamma(n + 1) - LogGamma(k + 1) - LogGamma(n - k + 1);
}

// The hypergeometric law of the errors in `after` given the window's totals.
struct Hypergeometric {
  double population, successes, draws;  // N, K, n
  double lo() const { return std::max(0.0, draws + successes - population); }
  double hi() const { return std::min(draws, successes); }
  double LogPmf(double x) const {
    return LogChoose(successes, x) + LogChoose(population - successes, draws - x) -
           LogChoose(population, draws);
  }
  // Ratio(j) = Pmf(j + 1) / Pmf(j).
  double Ratio(double j) const {
    return (successes - j) * (draws - j) / ((j + 1) * (population - successes - draws + j + 1));
  }
};

Hypergeometric LawOf(const IterationErrors& before, const IterationErrors& after) {
  return {static_cast<double>(before.examples + after.examples),
          static_cast<double>(before.errors + after.errors), static_cast<double>(after.examples)};
}

// Tail sums the law's probabilities from x outwards (step +1: the upper tail; -1: the lower) in
// log space, so that a tail starting far out (where each term underflows) still sums right.
double Tail(const Hypergeometric& h, double x, int step) {
  double log_term = h.LogPmf(x);
  double log_max = log_term, sum = 0;  // sum of exp(log_term - log_max)
  for (double j = x;;) {
    if (log_term > log_max) {
      sum *= std::exp(log_max - log_term);
      log_max = log_term;
    }
    const double term = std::exp(log_term - log_max);
    sum += term;
    if (term < 1e-17 * sum && log_term < log_max) break;  // past the mode, negligible
    const double next = j + step;
    if (next < h.lo() || next > h.hi()) break;
    log_term += step > 0 ? std::log(h.Ratio(j)) : -std::log(h.Ratio(next));
    j = next;
  }
  return std::clamp(std::exp(log_max + std::log(sum)), 0.0, 1.0);
}

}  // namespace

double FisherUpperTail(const IterationErrors& before, const IterationErrors& after) {
  if (before.examples == 0 || after.examples == 0) return 1.0;
  const Hypergeometric h = LawOf(before, after);
  const double x = static_cast<double>(after.errors);
  if (x <= h.lo()) return 1.0;
  return Tail(h, x, +1);
}

double FisherLowerTail(const IterationErrors& before, const IterationErrors& after) {
  if (before.examples == 0 || after.examples == 0) return 1.0;
  const Hypergeometric h = LawOf(before, after);
  const double x = static_cast<double>(after.errors);
  if (x >= h.hi()) return 1.0;
  return Tail(h, x, -1);
}

std::vector<std::size_t> ErrorWindow::LaterSizes(std::size_t k) {
  std::vector<std::size_t> out;
  for (std::size_t p = 1; p < k; p *= 2) {
    out.push_back(p);
    if (p >= 2 && p + p / 2 < k) out.push_back(p + p / 2);
  }
  return out;
}

RiseTest ErrorWindow::AddAndTest(IterationErrors iteration, double delta) {
  RiseTest best;
  if (iteration.examples == 0) return best;
  Append(iteration);
  const std::size_t k = iterations_.size();
  const std::vector<std::size_t> sizes = LaterSizes(k);
  if (sizes.empty()) return best;
  best.threshold = delta / static_cast<double>(sizes.size());
  std::size_t fall_split = 0;
  double fall_p = 1.0;
  IterationErrors after;
  std::size_t in_after = 0;
  const IterationErrors total = Total();
  for (std::size_t size : sizes) {
    for (; in_after < size; ++in_after) after += iterations_[k - 1 - in_after];
    const IterationErrors before{total.errors - after.errors, total.examples - after.examples};
    const std::size_t split = k - size;
    best.max_rise = std::max(best.max_rise, after.rate() - before.rate());
    const double rise = FisherUpperTail(before, after);
    if (best.split == 0 || rise < best.p_value) {
      best.p_value = rise;
      best.split = static_cast<int>(split);
      best.before = before;
      best.after = after;
    }
    const double fall = FisherLowerTail(before, after);
    if (fall < fall_p) {
      fall_p = fall;
      fall_split = split;
    }
  }
  best.alarm = best.p_value <= best.threshold;
  if (!best.alarm && fall_p <= best.threshold) {
    iterations_.erase(iterations_.begin(),
                      iterations_.begin() + static_cast<std::ptrdiff_t>(fall_split));
  }
  return best;
}

void ErrorWindow::KeepFirst(std::size_t n) {
  if (n < iterations_.size()) {
    iterations_.erase(iterations_.begin() + static_cast<std::ptrdiff_t>(n), iterations_.end());
  }
}

void ErrorWindow::Append(IterationErrors iteration) {
  iterations_.push_back(iteration);
  if (iterations_.size() > kMaxIterations) iterations_.pop_front();
}

IterationErrors ErrorWindow::Total() const {
  IterationErrors total;
  for (const IterationErrors& i : iterations_) total += i;
  return total;
}

}  // namespace oldex::context
