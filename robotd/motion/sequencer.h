// sequencer.h — frames → one JointSequence (paper §3.2, §4.1, §5.1): a frame whose arm
// landmarks barely moved since the last recorded one is not recorded (§3.2.1); each recorded
// frame's landmarks give the arm's joint angles (θ2 from shoulder and elbow, θ3 also needs the
// hand); the tracks are repaired (track.h) and resampled to exactly F frames between the externally
// given start and stop times; the high-level motion segments (arm up / down per frame, §3.2.3) come
// with the result.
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

struct SequencerOptions {
  RepairOptions repair;
  // Paper §3.2.1: "recording is skipped when ... motion between captures is insignificant".
  // A frame is recorded when one of the arm's landmarks moved at least this far (pixels) since
  // the last recorded frame, or appeared or vanished; 0 records every frame.  The last frame of
  // a hold is recorded when motion resumes (or the sequence ends), so skipping loses nothing:
  // resampling interpolates linearly between recorded frames.
  double min_motion_px = 1.0;
};

struct SequenceResult {
  behavior::JointSequence sequence;
  std::map<std::string, RepairStats> repairs;        // per joint
  std::map<std::string, std::vector<int>> segments;  // per joint, per frame: +1 up, −1 down
  int frames_seen = 0;                               // frames added
  int frames_recorded = 0;                           // of those, the ones with significant motion
};

class Sequencer {
 public:
  explicit Sequencer(const LandmarkDetector& detector, ArmLandmarks arm = {},
                     SequencerOptions options = {})
      : detector_(detector), arm_(arm), options_(options) {}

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
  struct Sample {
    double t;
    std::optional<double> theta2, theta3;
  };
  void Record(const Sample& s);

  SequencerOptions options_;
  Track theta2_, theta3_;  // the recorded frames
  int seen_ = 0;
  std::vector<std::optional<cv::Point2d>> last_;  // the arm's landmarks when last recorded
  std::optional<Sample> held_;                    // the last frame not recorded, if any
};

}  // namespace oldex::robotd
