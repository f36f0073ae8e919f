// virtual_robot.h — the paper's "virtual KHR-1" role (docs/architecture.md#virtual-bodies): draws a
// KHR-1-like figure facing the camera, with the twelve coloured stickers of §3.2.1 at its
// landmarks, from joint angles, at 640×480 by default.  Optional sensor noise and blur; stickers
// can be hidden (a lost limb delivers nothing).  The ground-truth sticker centres come with the
// image, so vision can be tested against them.
//
//   VirtualRobot robot;
//   RenderedFrame f = robot.Render({.right = {.theta2_deg = 40, .theta3_deg = 140}});
//   cv::imwrite("frame.png", f.image);
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/stickers/stickers.h"

namespace oldex::sim {

struct ArmPose {
  double theta2_deg = 0;    // shoulder: 0 = hanging down, 90 = horizontal, 180 = up
  double theta3_deg = 180;  // interior elbow angle: 180 = straight
};

struct Pose {
  ArmPose left, right;
};

struct RenderOptions {
  int width = 640, height = 480;
  int sticker_radius = 7;
  double noise_sigma = 0;  // Gaussian pixel noise, grey levels
  int blur = 0;            // Gaussian blur kernel size (odd), 0 = none
  std::uint64_t seed = 1;
  std::set<std::string> hidden;  // landmarks not drawn (e.g. a lost forearm's)
};

// What RenderOptions' noise and blur may be, wherever they come from (flags, robot.yaml): a
// blur kernel is 0 (none) or odd up to kMaxBlur; the noise is 0 to kMaxNoiseSigma grey levels.
inline constexpr int kMaxBlur = 99;
inline constexpr double kMaxNoiseSigma = 255;
inline bool IsBlurKernel(int blur) {
  return blur == 0 || (blur > 0 && blur <= kMaxBlur && blur % 2);
}
inline bool IsNoiseSigma(double sigma) { return sigma >= 0 && sigma <= kMaxNoiseSigma; }

struct RenderedFrame {
  cv::Mat image;                               // CV_8UC3, BGR
  std::map<std::string, cv::Point2d> centres;  // ground truth of the visible stickers
};

class VirtualRobot {
 public:
  explicit VirtualRobot(RenderOptions options = {}) : options_(std::move(options)) {}
  RenderedFrame Render(const Pose& pose) const;
  const RenderOptions& options() const { return options_; }

  // Geometry, pixels: where the shoulders sit and the segments' lengths.
  // The arms stay in the image's upper half in every pose, as the paper's regions assume.
  static constexpr double kUpperArm = 60, kForearm = 55;

 private:
  RenderOptions options_;
};

}  // namespace oldex::sim
