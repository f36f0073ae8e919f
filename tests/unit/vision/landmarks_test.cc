// Landmark detection on rendered images with known sticker centres (common/sim), and the joint
// angles recovered from them (common/kinematics).
#include "robotd/vision/landmarks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/kinematics/arm.h"
#include "common/sim/virtual_robot.h"
#include "common/stickers/stickers.h"

namespace oldex::robotd {
namespace {

double WorstError(const sim::RenderedFrame& f, const std::vector<std::optional<cv::Point2d>>& got,
                  const std::vector<LandmarkSpec>& specs) {
  double worst = 0;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    auto truth = f.centres.find(specs[i].name);
    if (truth == f.centres.end()) continue;
    EXPECT_TRUE(got[i].has_value()) << specs[i].name;
    if (!got[i]) continue;
    worst = std::max(worst, cv::norm(*got[i] - truth->second));
  }
  return worst;
}

const std::vector<sim::Pose> kPoses = {
    {{0, 180}, {0, 180}},   {{40, 140}, {90, 160}}, {{130, 90}, {40, 140}},
    {{90, 160}, {130, 90}}, {{65, 120}, {20, 170}},
};

TEST(LandmarkDetector, FindsEveryStickerWithinOnePixelOnCleanFrames) {
  const sim::VirtualRobot robot;
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  for (const sim::Pose& p : kPoses) {
    const sim::RenderedFrame f = robot.Render(p);
    const auto got = detector.Detect(f.image);
    EXPECT_LT(WorstError(f, got, detector.specs()), 1.0);
  }
}

TEST(LandmarkDetector, ACoarseFirstPassGivesTheSameCentresOnCleanFrames) {
  const sim::VirtualRobot robot;
  const LandmarkDetector exact(PaperLandmarks(640, 480));
  const LandmarkDetector coarse(PaperLandmarks(640, 480), {.coarse_step = 2});
  for (const sim::Pose& p : kPoses) {
    const sim::RenderedFrame f = robot.Render(p);
    const auto a = exact.Detect(f.image), b = coarse.Detect(f.image);
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_TRUE(a[i] && b[i]) << exact.specs()[i].name;
      EXPECT_LT(cv::norm(*a[i] - *b[i]), 0.01) << exact.specs()[i].name;
    }
  }
}

TEST(LandmarkDetector, StaysCloseUnderNoiseAndBlur) {
  const sim::VirtualRobot robot({.noise_sigma = 10, .blur = 5, .seed = 3});
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  for (const sim::Pose& p : kPoses) {
    const sim::RenderedFrame f = robot.Render(p);
    EXPECT_LT(WorstError(f, detector.Detect(f.image), detector.specs()), 2.0);
  }
}

TEST(LandmarkDetector, AHiddenStickerIsMissingNotGuessed) {
  const sim::VirtualRobot robot({.hidden = {"right_hand", "left_elbow"}});
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  const auto got = detector.Detect(robot.Render(kPoses[1]).image);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const std::string& name = detector.specs()[i].name;
    EXPECT_EQ(got[i].has_value(), name != "right_hand" && name != "left_elbow") << name;
  }
}

// The ±20 px trim (paper §3.2.1): a stray speck of a sticker's colour near it is trimmed away
// entirely; a far one still pulls the first mean, and the trim removes most of that pull.
TEST(LandmarkDetector, TheTrimRemovesStraySpecksOfTheSameColour) {
  const sim::VirtualRobot robot;
  const LandmarkDetector trimmed(PaperLandmarks(640, 480));
  const LandmarkDetector raw(PaperLandmarks(640, 480), {.trim = 1e9});
  const sim::RenderedFrame clean = robot.Render(kPoses[2]);
  const cv::Point2d truth = clean.centres.at("left_shoulder");
  const stickers::Colour& c = stickers::Colours()[0];
  const cv::Scalar red(c.b, c.g, c.r);

  sim::RenderedFrame near = clean;
  near.image = clean.image.clone();
  cv::circle(near.image, cv::Point(static_cast<int>(truth.x) + 30, static_cast<int>(truth.y) - 25),
             2, red, cv::FILLED);
  EXPECT_GT(cv::norm(*raw.Detect(near.image)[0] - truth), 1.0);
  EXPECT_LT(cv::norm(*trimmed.Detect(near.image)[0] - truth), 0.5);

  sim::RenderedFrame far = clean;
  far.image = clean.image.clone();
  cv::circle(far.image, cv::Point(40, 30), 2, red, cv::FILLED);
  const double pulled = cv::norm(*raw.Detect(far.image)[0] - truth);
  EXPECT_GT(pulled, 10.0);
  EXPECT_LT(cv::norm(*trimmed.Detect(far.image)[0] - truth), pulled / 3);
}

// Vision end to end: angles from the detected centres match the pose (the paper's Table I
// shows ~3° for its real camera; rendering is cleaner).
TEST(LandmarkDetector, RecoversTheArmAnglesOfThePose) {
  const sim::VirtualRobot robot({.noise_sigma = 6, .blur = 3});
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  for (const sim::Pose& p : kPoses) {
    const auto got = detector.Detect(robot.Render(p).image);
    const auto right = kinematics::ArmFromLandmarks({got[3]->x, got[3]->y}, {got[4]->x, got[4]->y},
                                                    {got[5]->x, got[5]->y});
    ASSERT_TRUE(right.has_value());
    EXPECT_NEAR(right->theta2_deg, p.right.theta2_deg, 1.5);
    EXPECT_NEAR(right->theta3_deg, p.right.theta3_deg, 2.5);
    EXPECT_NEAR(right->a2, sim::VirtualRobot::kUpperArm, 1.5);
  }
}

// The detector's shortcuts (the lookup table, skipping unsaturated blocks) change nothing:
// against a per-pixel reference — each pixel's table cell centre converted to HSV by OpenCV
// and tested against the spec's range, then the mean and the ±trim mean — on frames full of
// random saturated specks, stickers and edges, every centre agrees.
TEST(LandmarkDetector, AgreesWithAPerPixelReference) {
  const auto specs = PaperLandmarks(640, 480);
  const LandmarkDetector detector(specs);
  cv::RNG rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    sim::RenderedFrame f = sim::VirtualRobot({.noise_sigma = 3.0 * trial, .seed = 5u + trial})
                               .Render(kPoses[static_cast<std::size_t>(trial) % kPoses.size()]);
    for (int k = 0; k < 40 * trial; ++k) {  // specks of random colours, some saturated
      cv::circle(f.image, {rng.uniform(0, 640), rng.uniform(0, 480)}, rng.uniform(0, 3),
                 cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)),
                 cv::FILLED);
    }
    cv::Mat cell(f.image.size(), CV_8UC3), hsv;
    for (int y = 0; y < f.image.rows; ++y) {
      for (int x = 0; x < f.image.cols; ++x) {
        const cv::Vec3b v = f.image.at<cv::Vec3b>(y, x);
        cell.at<cv::Vec3b>(y, x) = {static_cast<std::uint8_t>((v[0] & 0xF8) | 4),
                                    static_cast<std::uint8_t>((v[1] & 0xF8) | 4),
                                    static_cast<std::uint8_t>((v[2] & 0xF8) | 4)};
      }
    }
    cv::cvtColor(cell, hsv, cv::COLOR_BGR2HSV);
    const auto got = detector.Detect(f.image);
    for (std::size_t i = 0; i < specs.size(); ++i) {
      const LandmarkSpec& s = specs[i];
      cv::Mat mask(hsv.size(), CV_8U, cv::Scalar(0));
      for (int y = s.region.y; y < s.region.y + s.region.height; ++y) {
        for (int x = s.region.x; x < s.region.x + s.region.width; ++x) {
          const cv::Vec3b h = hsv.at<cv::Vec3b>(y, x);
          const bool hue = s.hsv_low[0] <= s.hsv_high[0]
                               ? h[0] >= s.hsv_low[0] && h[0] <= s.hsv_high[0]
                               : h[0] >= s.hsv_low[0] || h[0] <= s.hsv_high[0];
          mask.at<std::uint8_t>(y, x) = hue && h[1] >= s.hsv_low[1] && h[1] <= s.hsv_high[1] &&
                                        h[2] >= s.hsv_low[2] && h[2] <= s.hsv_high[2];
        }
      }
      std::vector<cv::Point> on;
      cv::findNonZero(mask, on);
      if (on.size() < 12) {
        EXPECT_FALSE(got[i].has_value()) << s.name << " trial " << trial;
        continue;
      }
      double mx = 0, my = 0;
      for (const cv::Point& p : on) mx += p.x, my += p.y;
      mx /= static_cast<double>(on.size());
      my /= static_cast<double>(on.size());
      double tx = 0, ty = 0;
      int tn = 0;
      for (const cv::Point& p : on) {
        if (std::abs(p.x - mx) > 20 || std::abs(p.y - my) > 20) continue;
        tx += p.x, ty += p.y, ++tn;
      }
      if (tn < 12) {
        EXPECT_FALSE(got[i].has_value()) << s.name << " trial " << trial;
        continue;
      }
      ASSERT_TRUE(got[i].has_value()) << s.name << " trial " << trial;
      EXPECT_NEAR(got[i]->x, tx / tn, 1e-9) << s.name << " trial " << trial;
      EXPECT_NEAR(got[i]->y, ty / tn, 1e-9) << s.name << " trial " << trial;
    }
  }
}

}  // namespace
}  // namespace oldex::robotd
