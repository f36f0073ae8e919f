// sequencer.h — frames → one JointSequence (paper §3.2, §4.1, §5.1): each frame's landmarks
// give the arm's joint angles (θ2 from shoulder and elbow, θ3 also needs the hand); the tracks
// are repaired (track.h) and resampled to exactly F frames between the externally given start
// and stop times; the high-level motion segments (arm up / down per frame, §3.2.3) come with
// the result.
//
//   Sequencer seq(detector);
//   for (auto& f : frames) seq.Add(f.t, f.image);
//   auto r = seq.Finish(start, stop, 15);      // r->sequence.joints = {"theta2", "theta3"}
//
// A joint seen in no frame is left out of the sequence (the robot does not deliver it: a
// configuration change for OLDEX); one seen in some frames is repaired, with the repairs
// counted.  Thread safety: none.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "common/behavior/joint_sequence.h"
#include "robotd/motion/track.h"
#include "robotd/vision/landmarks.h"

namespace oldex::robotd {

// Which landmarks (indices into the detector's specs) make the arm.
struct ArmLandmarks {
  int shoulder = 3, elbow = 4, hand = 5;  // the right arm of PaperLandmarks
};

struct SequenceResult {
  behavior::JointSequence sequence;
  std::map<std::string, RepairStats> repairs;        // per joint
  std::map<std::string, std::vector<int>> segments;  // per joint, per frame: +1 up, −1 down
  int frames_seen = 0;
};

class Sequencer {
 public:
  explicit Sequencer(const LandmarkDetector& detector, ArmLandmarks arm = {},
                     RepairOptions repair = {})
      : detector_(detector), arm_(arm), repair_(repair) {}

  // Add detects the frame's landmarks and adds them; AddCentres adds centres found elsewhere
  // (one per detector spec, in its order; nullopt = missing), e.g. `oldex-robotd detect`'s.
  void Add(double t, const cv::Mat& frame);
  void AddCentres(double t, const std::vector<std::optional<cv::Point2d>>& centres);

  // Finish: FAILED_PRECONDITION when no frame was added or no joint was seen; INVALID_ARGUMENT
  // for frames < 2 or stop <= start.
  absl::StatusOr<SequenceResult> Finish(double start, double stop, int frames) const;

 private:
  const LandmarkDetector& detector_;
  ArmLandmarks arm_;
  RepairOptions repair_;
  Track theta2_, theta3_;
};

}  // namespace oldex::robotd
