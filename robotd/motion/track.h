// track.h — one joint's angle over time as vision measured it, and what robotd does to it
// before it becomes a sequence: repair (paper §5.1) and resampling to F frames (§4.1).
//
//   Track t{{0.00, 0.04, 0.08}, {40.0, std::nullopt, 44.0}};
//   RepairStats r = Repair(t, {.max_speed_deg_s = 600});       // the gap is interpolated
//   std::vector<double> frames = Resample(t, 0.0, 0.08, 15);   // 15 evenly spaced frames
#pragma once

#include <optional>
#include <vector>

namespace oldex::robotd {

struct Track {
  std::vector<double> t;                     // seconds, increasing
  std::vector<std::optional<double>> angle;  // degrees; nullopt = indeterminable in that frame
};

struct RepairOptions {
  // A joint cannot move faster than this; a sample implying more, from the last good one, is
  // an outlier.  KRS-784 servos do about 60° in 0.14 s, ~430°/s; 600°/s leaves margin.
  double max_speed_deg_s = 600;
};

struct RepairStats {
  int indeterminable = 0;  // missing samples filled
  int too_fast = 0;        // outliers replaced
  int unrepairable = 0;    // left missing: no good sample on one side (track ends)
};

// Repair replaces each missing sample, and each sample that implies a speed above the limit
// from the last good one, by linear interpolation in time between its good neighbours.  The
// first and last samples cannot be interpolated; if bad, they stay missing (counted).
RepairStats Repair(Track& track, const RepairOptions& options = {});

// Resample returns `frames` values at evenly spaced times from `start` to `stop` (both
// included), linearly interpolated between present samples; a time outside the present samples
// takes the nearest one.  Empty if the track has no present sample.
std::vector<double> Resample(const Track& track, double start, double stop, int frames);

// Segment: the high-level motion of §3.2.3 per frame — +1 arm going up, −1 going down, 0 still
// (a change below `dead_band` degrees).
std::vector<int> Segments(const std::vector<double>& frames, double dead_band = 2);

}  // namespace oldex::robotd
