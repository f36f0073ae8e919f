// hth_motion.h — HeartToHeart (RCB-1 era) CSV motions (docs/rcb1.md §3): read them,
// play them on a KHR-1's two boards, or store them on the boards as a motion.
//
// The CSV: a header line (skipped); per row, two ignored columns, the speed code (0–7), then
// 24 channel values relative to the home pose (channels 1–12 on board 0, 13–24 on board 1),
// 225 meaning "unused: keep home".  Absolute = home + relative, clamped to 0..180.
//
//   auto poses = ReadHthCsv("Sample_FWD.csv");
//   PlayHth(driver, *poses, {*driver.GetHome(0), *driver.GetHome(1)});
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>
#include "absl/strings/string_view.h"

#include "absl/status/statusor.h"
#include "robotd/serial/rcb1_driver.h"

namespace oldex::robotd {

inline constexpr int kHthChannels = 24;
inline constexpr int kHthUnused = 225;

struct HthPose {
  int speed = 0;
  std::array<std::optional<int>, kHthChannels> relative;  // nullopt = keep home
};

using KhrHome = std::array<rcb1::Positions, 2>;  // boards 0 and 1

// ParseHthCsv: INVALID_ARGUMENT "name:line: what" for a short row, a bad number or speed.
absl::StatusOr<std::vector<HthPose>> ParseHthCsv(absl::string_view text, absl::string_view name);
absl::StatusOr<std::vector<HthPose>> ReadHthCsv(const std::string& path);

// Absolute positions of `pose` on `board` (0 or 1).
rcb1::Positions HthPositions(const HthPose& pose, int board, const KhrHome& home);

// PlayHth sends each pose to both boards (FD, the pose's speed) and waits the heuristic of
// docs/rcb1.md §1.3 heuristic time for it, max(max |Δ°|, 10) × seconds-per-degree(speed), divided
// by `time_scale` (an emulator's clock; 1 for a robot).
absl::Status PlayHth(rcb1::Rcb1Driver& driver, const std::vector<HthPose>& poses,
                     const KhrHome& home, double time_scale = 1);

// StorableHth: INVALID_ARGUMENT "N poses; a stored motion holds 100" if the poses do not fit
// one stored motion (checked before any board is written to).
absl::Status StorableHth(const std::vector<HthPose>& poses);

// StoreHth writes the poses as stored motion `motion` on both boards (F9 per pose, then F7),
// to be played later with PlayMotion.  StorableHth's error beyond 100 poses.
absl::Status StoreHth(rcb1::Rcb1Driver& driver, const std::vector<HthPose>& poses,
                      const KhrHome& home, int motion);

}  // namespace oldex::robotd
