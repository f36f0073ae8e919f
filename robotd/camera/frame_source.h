// frame_source.h — where robotd's frames come from: a camera (V4L2 index or device path,
// FireWire/IIDC through OpenCV's CAP_FIREWIRE), a video file, an image-sequence pattern, or the
// virtual robot's renderer showing a stage (the teacher's body poses,
// docs/architecture.md#virtual-bodies).
//
//   auto cam = OpenFrameSource("/dev/video0");   // or "0", "firewire:0", "run.avi",
//   while (auto f = (*cam)->Next()) { ... }      //    "frames/%04d.png"
//
// Every frame carries a monotonic timestamp in seconds: the capture time for a camera, the
// frame's position for a file or pattern (index / fps when the file has no times), f / fps for
// a stage.  An unreadable frame is counted, logged and skipped; a source that ends returns
// nullopt.
//
// Thread safety: none; one reader per source.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "absl/status/statusor.h"
#include "common/behavior/joint_sequence.h"
#include "common/sim/virtual_robot.h"

namespace oldex::robotd {

struct TimedFrame {
  cv::Mat image;  // CV_8UC3, BGR
  double t = 0;   // seconds, monotonic
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Next: the next readable frame, or nullopt at the end.
  virtual std::optional<TimedFrame> Next() = 0;
  virtual std::uint64_t unreadable() const = 0;
  // live: a device (V4L2, FireWire), which may come back when opened again; not a file.
  virtual bool live() const { return false; }
  virtual std::string describe() const = 0;
};

struct SourceOptions {
  double fps = 30;  // for files and patterns without timestamps
  // A device is given up after this many unreadable frames in a row (a file after one: the
  // end).
  int max_consecutive_failures = 30;
};

// OpenFrameSource: UNAVAILABLE when the camera or file cannot be opened (the message says
// which and why), INVALID_ARGUMENT for a spec it cannot read.
absl::StatusOr<std::unique_ptr<FrameSource>> OpenFrameSource(const std::string& spec,
                                                             const SourceOptions& options = {});

// StageSource renders a stage: frame f shows the right arm at the stage's theta2/theta3 of that
// frame (the left arm hangs); a joint missing from a frame hides what only it would show —
// no theta3 hides the right hand's sticker, no theta2 the right elbow's and hand's.
std::unique_ptr<FrameSource> StageSource(behavior::JointSequence stage, double fps,
                                         sim::RenderOptions render);

}  // namespace oldex::robotd
