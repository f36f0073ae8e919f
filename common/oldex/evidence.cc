#include "common/oldex/evidence.h"

#include <algorithm>
#include <cmath>

namespace oldex::context {
namespace {

double LogChoose(double n, double k) {
  return std::lgamma(n + 1) - std::lgamma(k + 1) - std::lgamma(n - k + 1);
}

// The hypergeometric law of the errors in `after` given the window's totals.
struct Hypergeometric {
  double population, successes, draws;  // N, K, n
  double lo() const { return std::max(0.0, draws + successes - population); }
  double hi() const { return std::min(draws, successes); }
  double Pmf(double x) const {
    return std::exp(LogChoose(successes, x) + LogChoose(population - successes, draws - x) -
                    LogChoose(population, draws));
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

// Sum adds terms until they stop mattering: once they shrink and fall below 1e-17 of the sum.
class TailSum {
 public:
  bool Add(double term) {
    const bool shrinking = term < last_;
    last_ = term;
    sum_ += term;
    return !(shrinking && term <= sum_ * 1e-17);
  }
  double value() const { return std::clamp(sum_, 0.0, 1.0); }

 private:
  double sum_ = 0, last_ = 0;
};

}  // namespace

double FisherUpperTail(const IterationErrors& before, const IterationErrors& after) {
  if (before.examples == 0 || after.examples == 0) return 1.0;
  const Hypergeometric h = LawOf(before, after);
  const double x = static_cast<double>(after.errors);
  if (x <= h.lo()) return 1.0;
  TailSum tail;
  double term = h.Pmf(x);
  for (double j = x; j <= h.hi() && tail.Add(term); ++j) term *= h.Ratio(j);
  return tail.value();
}

double FisherLowerTail(const IterationErrors& before, const IterationErrors& after) {
  if (before.examples == 0 || after.examples == 0) return 1.0;
  const Hypergeometric h = LawOf(before, after);
  const double x = static_cast<double>(after.errors);
  if (x >= h.hi()) return 1.0;
  TailSum tail;
  double term = h.Pmf(x);
  for (double j = x; j >= h.lo() && tail.Add(term); --j) term /= h.Ratio(j - 1);
  return tail.value();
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
