#include "common/experiments/detectors.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace oldex::experiments {

void Ddm::Add(bool error) {
  ++n_;
  p_ += (error - p_) / n_;
  const double s = std::sqrt(p_ * (1 - p_) / n_);
  if (n_ < 30) return;
  if (p_ + s <= p_min_ + s_min_) {
    p_min_ = p_;
    s_min_ = s;
  }
  // Strictly above, as MOA's DDM: at a perfect record (p = s = 0) nothing has risen.
  if (p_ + s > p_min_ + 3 * s_min_) drift_ = true;
}

void PageHinkley::Add(bool error) {
  ++n_;
  mean_ += (error - mean_) / n_;
  m_ += error - mean_ - 0.005;
  m_min_ = std::min(m_min_, m_);
  if (m_ - m_min_ > 50) drift_ = true;
}

void Adwin::Add(bool error) {
  current_.first += error;
  current_.second += 1;
}

void Adwin::EndIteration() {
  if (current_.second == 0) return;
  buckets_.push_back(current_);
  current_ = {0, 0};
  while (buckets_.size() > 1 && Cut()) {
  }
}

bool Adwin::Cut() {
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
      return true;
    }
  }
  return false;
}

}  // namespace oldex::experiments
