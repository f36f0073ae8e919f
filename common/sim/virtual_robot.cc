#include "common/sim/virtual_robot.h"

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace oldex::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

// Arm points in image coordinates (y down).  The figure faces the camera, so its right arm is
// on the image's left; θ2 swings each arm outwards.
void Arm(const cv::Point2d& shoulder, const ArmPose& a, double outward, cv::Point2d& elbow,
         cv::Point2d& hand) {
  const double up = a.theta2_deg * kDeg;
  elbow = shoulder + VirtualRobot::kUpperArm * cv::Point2d(outward * std::sin(up), std::cos(up));
  const double fore = up + (180 - a.theta3_deg) * kDeg;
  hand = elbow + VirtualRobot::kForearm * cv::Point2d(outward * std::sin(fore), std::cos(fore));
}

}  // namespace

RenderedFrame VirtualRobot::Render(const Pose& pose) const {
  const RenderOptions& o = options_;
  RenderedFrame f;
  f.image = cv::Mat(o.height, o.width, CV_8UC3, cv::Scalar(40, 35, 30));
  const double cx = o.width / 2.0, sy = o.height / 480.0;
  const cv::Point2d r_shoulder(cx - 45, 105 * sy), l_shoulder(cx + 45, 105 * sy);
  cv::Point2d r_elbow, r_hand, l_elbow, l_hand;
  Arm(r_shoulder, pose.right, -1, r_elbow, r_hand);
  Arm(l_shoulder, pose.left, +1, l_elbow, l_hand);
  const cv::Point2d r_hip(cx - 25, 300 * sy), l_hip(cx + 25, 300 * sy);
  const cv::Point2d r_knee(cx - 28, 370 * sy), l_knee(cx + 28, 370 * sy);
  const cv::Point2d r_foot(cx - 30, 440 * sy), l_foot(cx + 30, 440 * sy);
  const cv::Scalar body(150, 150, 150);
  auto line = [&](cv::Point2d a, cv::Point2d b, int w) {
    cv::line(f.image, a, b, body, w, cv::LINE_AA);
  };
  // Head, torso, limbs (a KHR-1's silhouette, roughly).
  cv::circle(f.image, cv::Point2d(cx, 62 * sy), 26, body, cv::FILLED, cv::LINE_AA);
  cv::rectangle(f.image, cv::Point2d(cx - 50, 90 * sy), cv::Point2d(cx + 50, 290 * sy), body,
                cv::FILLED);
  for (auto [a, b] : {std::pair{r_shoulder, r_elbow},
                      {r_elbow, r_hand},
                      {l_shoulder, l_elbow},
                      {l_elbow, l_hand}}) {
    line(a, b, 14);
  }
  for (auto [a, b] :
       {std::pair{r_hip, r_knee}, {r_knee, r_foot}, {l_hip, l_knee}, {l_knee, l_foot}}) {
    line(a, b, 18);
  }
  const cv::Point2d at[] = {l_shoulder, l_elbow, l_hand, r_shoulder, r_elbow, r_hand,
                            l_hip,      l_knee,  l_foot, r_hip,      r_knee,  r_foot};
  const std::vector<std::string>& names = stickers::LandmarkNames();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (o.hidden.count(names[i])) continue;
    // Sub-pixel centres: draw with 4 bits of fractional precision.
    const cv::Point p(static_cast<int>(std::lround(at[i].x * 16)),
                      static_cast<int>(std::lround(at[i].y * 16)));
    const stickers::Colour& c = stickers::ColourOf(i);
    cv::circle(f.image, p, o.sticker_radius * 16, cv::Scalar(c.b, c.g, c.r), cv::FILLED, cv::LINE_8,
               4);
    f.centres[names[i]] = at[i];
  }
  if (o.blur > 1) cv::GaussianBlur(f.image, f.image, cv::Size(o.blur | 1, o.blur | 1), 0);
  if (o.noise_sigma > 0) {
    cv::Mat noise(f.image.size(), CV_16SC3);
    cv::RNG rng(o.seed);  // local: rendering stays reproducible and thread-safe
    rng.fill(noise, cv::RNG::NORMAL, 0, o.noise_sigma);
    cv::Mat wide;
    f.image.convertTo(wide, CV_16SC3);
    wide += noise;
    wide.convertTo(f.image, CV_8UC3);  // saturates
  }
  return f;
}

}  // namespace oldex::sim
