// performer.h — motion playback: a motion plan (a joint sequence, frame by frame) becomes FD
// packets on the RCB-1 line, timed to the teacher's pace, and the poses the servos then hold
// are read back (FC) — the body as it was, which a virtual robot shows to its student.
//
//   Performer p(driver, JointMap::Defaults());
//   auto body = p.Perform(plan, {.frames_per_second = 15}, /*lost=*/{});
//
// First the body gets into the plan's first pose at full speed (not part of the performance).
// Then per frame: one FD packet per board used, carrying the mapped joints' servo positions; the
// board's other channels keep what FC reported before the motion (read-modify-write, as the
// reference advises for undocumented values); the speed code is the slowest whose heuristic
// moves the frame's largest step within three quarters of the frame period (rcb1::SpeedFor; the
// last quarter is for the line, the servos' spread and scheduling, so the pose read back at the
// frame's end is the one planned even on a busy host).  Then it waits out
// the frame and reads each board back.  A joint missing from a plan frame (NaN) holds its last
// position.  Joints in `lost` are neither commanded nor reported.
//
// Errors: the driver's (UNAVAILABLE after its retries); INVALID_ARGUMENT for an empty plan or
// a bad pace.  Thread safety: none (one driver, one caller).
#pragma once

#include <set>
#include <string>

#include "absl/status/statusor.h"
#include "common/behavior/joint_sequence.h"
#include "robotd/body/joint_map.h"
#include "robotd/serial/rcb1_driver.h"

namespace oldex::robotd {

struct PerformOptions {
  double frames_per_second = 15;
  // Virtual bodies only: the emulator's clock runs this many times faster than the wall clock,
  // so a performance takes 1/time_scale of its real time.  1 for a real robot.
  double time_scale = 1;
};

class Performer {
 public:
  Performer(rcb1::Rcb1Driver& driver, JointMap map) : driver_(driver), map_(std::move(map)) {}

  // Perform returns the body: for each plan frame, the mapped joints' angles read back.
  absl::StatusOr<behavior::JointSequence> Perform(const behavior::JointSequence& plan,
                                                  const PerformOptions& options,
                                                  const std::set<std::string>& lost);
  const JointMap& map() const { return map_; }

 private:
  rcb1::Rcb1Driver& driver_;
  JointMap map_;
};

}  // namespace oldex::robotd
