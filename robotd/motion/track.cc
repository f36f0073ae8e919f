#include "robotd/motion/track.h"

#include <algorithm>
#include <cmath>

namespace oldex::robotd {

RepairStats Repair(Track& track, const RepairOptions& options) {
  RepairStats stats;
  const std::size_t n = track.angle.size();
  std::vector<bool> good(n, false);
  int last = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (!track.angle[i]) {
      ++stats.indeterminable;
      continue;
    }
    if (last >= 0) {
      const double dt = track.t[i] - track.t[static_cast<std::size_t>(last)];
      const double speed =
          std::abs(*track.angle[i] - *track.angle[static_cast<std::size_t>(last)]) /
          std::max(dt, 1e-9);
      if (speed > options.max_speed_deg_s) {
        ++stats.too_fast;
        continue;
      }
    }
    good[i] = true;
    last = static_cast<int>(i);
  }
  // Fill every bad sample between two good ones.
  int prev = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (good[i]) {
      prev = static_cast<int>(i);
      continue;
    }
    std::size_t next = i + 1;
    while (next < n && !good[next]) ++next;
    if (prev < 0 || next >= n) {
      track.angle[i].reset();
      ++stats.unrepairable;
      continue;
    }
    const auto p = static_cast<std::size_t>(prev);
    const double w = (track.t[i] - track.t[p]) / (track.t[next] - track.t[p]);
    track.angle[i] = *track.angle[p] + w * (*track.angle[next] - *track.angle[p]);
  }
  return stats;
}

std::vector<double> Resample(const Track& track, double start, double stop, int frames) {
  std::vector<std::pair<double, double>> pts;
  for (std::size_t i = 0; i < track.t.size(); ++i) {
    if (track.angle[i]) pts.emplace_back(track.t[i], *track.angle[i]);
  }
  if (pts.empty() || frames <= 0) return {};
  std::vector<double> out;
  for (int f = 0; f < frames; ++f) {
    const double t = frames == 1 ? start : start + (stop - start) * f / (frames - 1);
    auto hi = std::lower_bound(pts.begin(), pts.end(), t,
                               [](const auto& p, double v) { return p.first < v; });
    if (hi == pts.begin()) {
      out.push_back(pts.front().second);
    } else if (hi == pts.end()) {
      out.push_back(pts.back().second);
    } else {
      const auto lo = hi - 1;
      const double w = (t - lo->first) / (hi->first - lo->first);
      out.push_back(lo->second + w * (hi->second - lo->second));
    }
  }
  return out;
}

std::vector<int> Segments(const std::vector<double>& frames, double dead_band) {
  std::vector<int> out(frames.size(), 0);
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const double d = frames[i] - frames[i - 1];
    out[i] = d > dead_band ? 1 : d < -dead_band ? -1 : 0;
  }
  return out;
}

}  // namespace oldex::robotd
