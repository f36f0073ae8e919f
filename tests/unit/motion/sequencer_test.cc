// Frames to sequences: the virtual stage renders a teacher's poses, the sequencer recovers the
// joint angles through the same vision pipeline robotd runs (landmarks → kinematics → repair →
// resampling), and the file and image-pattern frame sources read what OpenCV wrote.
#include "robotd/motion/sequencer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "common/behavior/catalog.h"
#include "robotd/camera/frame_source.h"
#include "tests/testing/scratch_dir.h"

namespace oldex::robotd {
namespace {

behavior::JointSequence Stage(const behavior::BehaviorTemplate& b) {
  behavior::JointSequence s;
  s.joints = {"theta2", "theta3"};
  s.angles = {b.theta2, b.theta3};
  return s;
}

TEST(Sequencer, RecoversEveryCatalogBehaviourFromTheVirtualStage) {
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  double worst = 0;
  for (const auto& b : behavior::PaperBehaviors()) {
    Sequencer seq(detector);
    auto source = StageSource(Stage(b), 5, {});
    while (auto f = source->Next()) seq.Add(f->t, f->image);
    auto r = seq.Finish(0, 14 / 5.0, 15);
    ASSERT_TRUE(r.ok()) << b.name << ": " << r.status();
    ASSERT_EQ(r->sequence.joints, (std::vector<std::string>{"theta2", "theta3"}));
    EXPECT_EQ(r->frames_seen, 15);
    for (int f = 0; f < 15; ++f) {
      worst = std::max(worst, std::abs(r->sequence.angles[0][f] - b.theta2[f]));
      worst = std::max(worst, std::abs(r->sequence.angles[1][f] - b.theta3[f]));
    }
    EXPECT_EQ(r->repairs["theta2"].indeterminable, 0) << b.name;
  }
  // Without noise the trimmed sticker centres are sub-pixel; at 55-60 px segments that is
  // well under a degree.
  EXPECT_LT(worst, 1.0);
}

TEST(Sequencer, NoiseAndBlurStayWithinTableIsErrorClass) {
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  const auto& b = behavior::PaperBehaviors()[3];  // exercise: the widest range
  Sequencer seq(detector);
  auto source = StageSource(Stage(b), 5, {.noise_sigma = 6, .blur = 3, .seed = 7});
  while (auto f = source->Next()) seq.Add(f->t, f->image);
  auto r = seq.Finish(0, 14 / 5.0, 15);
  ASSERT_TRUE(r.ok()) << r.status();
  for (int f = 0; f < 15; ++f) {
    EXPECT_NEAR(r->sequence.angles[0][f], b.theta2[f], 2.5) << f;
    EXPECT_NEAR(r->sequence.angles[1][f], b.theta3[f], 2.5) << f;
  }
}

TEST(Sequencer, ALostForearmDropsTheElbowAndKeepsTheShoulder) {
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  behavior::JointSequence stage = Stage(behavior::PaperBehaviors()[0]);
  stage.joints.pop_back();  // the teacher no longer has theta3: its hand sticker is gone
  stage.angles.pop_back();
  Sequencer seq(detector);
  auto source = StageSource(stage, 5, {});
  while (auto f = source->Next()) seq.Add(f->t, f->image);
  auto r = seq.Finish(0, 14 / 5.0, 15);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->sequence.joints, std::vector<std::string>{"theta2"});
}

TEST(Sequencer, ResamplesToTheFramesAskedAndRepairsGaps) {
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  const sim::VirtualRobot robot;
  const sim::VirtualRobot no_elbow({.hidden = {"right_elbow"}});
  Sequencer seq(detector);
  // 0 → 90° over 10 frames at 0.1 s; frame 4 has its elbow sticker occluded.
  for (int i = 0; i <= 10; ++i) {
    const sim::Pose p{{}, {9.0 * i, 180}};
    seq.Add(0.1 * i, (i == 4 ? no_elbow : robot).Render(p).image);
  }
  auto r = seq.Finish(0, 1.0, 5);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->repairs["theta2"].indeterminable, 1);
  ASSERT_EQ(r->sequence.angles[0].size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(r->sequence.angles[0][k], 22.5 * k, 1.0) << k;
  EXPECT_EQ(r->segments["theta2"], (std::vector<int>{0, 1, 1, 1, 1}));
}

TEST(Sequencer, StillFramesAreNotRecordedAndNothingIsLost) {
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  const sim::VirtualRobot robot;
  Sequencer seq(detector), every(detector, {}, {.min_motion_px = 0});
  // Held at 30° for 6 frames, then raised to 90° over 6 frames.
  for (int i = 0; i < 12; ++i) {
    const double a = i < 6 ? 30 : 30 + 10.0 * (i - 5);
    const cv::Mat image = robot.Render({{}, {a, 170}}).image;
    seq.Add(0.1 * i, image);
    every.Add(0.1 * i, image);
  }
  auto r = seq.Finish(0, 1.1, 12), all = every.Finish(0, 1.1, 12);
  ASSERT_TRUE(r.ok() && all.ok());
  EXPECT_EQ(r->frames_seen, 12);
  EXPECT_EQ(r->frames_recorded, 8);  // the first, the hold's last, the six that moved
  EXPECT_EQ(all->frames_recorded, 12);
  for (int f = 0; f < 12; ++f) {
    EXPECT_NEAR(r->sequence.angles[0][f], all->sequence.angles[0][f], 1e-9) << f;
  }
}

TEST(Sequencer, SaysWhyItHasNoSequence) {
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  Sequencer empty(detector);
  EXPECT_EQ(empty.Finish(0, 1, 15).status().code(), absl::StatusCode::kFailedPrecondition);
  Sequencer blank(detector);
  blank.Add(0, cv::Mat(480, 640, CV_8UC3, cv::Scalar(40, 35, 30)));
  EXPECT_EQ(blank.Finish(0, 1, 15).status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(blank.Finish(1, 1, 15).status().code(), absl::StatusCode::kInvalidArgument);
}

using FrameFiles = testing::ScratchDir;

TEST_F(FrameFiles, AnImagePatternSkipsAndCountsUnreadableFiles) {
  const sim::VirtualRobot robot;
  for (int i = 0; i < 4; ++i) {
    const std::string path = (dir_ / ("f" + std::to_string(i) + ".png")).string();
    if (i == 2) {
      std::ofstream(path) << "not a png";
    } else {
      ASSERT_TRUE(cv::imwrite(path, robot.Render({}).image));
    }
  }
  auto source = OpenFrameSource((dir_ / "f%d.png").string(), {.fps = 10});
  ASSERT_TRUE(source.ok()) << source.status();
  std::vector<double> times;
  while (auto f = (*source)->Next()) {
    EXPECT_EQ(f->image.cols, 640);
    times.push_back(f->t);
  }
  EXPECT_EQ(times, (std::vector<double>{0, 0.1, 0.3}));
  EXPECT_EQ((*source)->unreadable(), 1u);
}

TEST_F(FrameFiles, AVideoFileIsReadWithItsTimes) {
  const std::string path = (dir_ / "run.avi").string();
  {
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, {640, 480});
    ASSERT_TRUE(w.isOpened()) << "OpenCV cannot write MJPG here";
    const sim::VirtualRobot robot;
    for (int i = 0; i < 10; ++i) w.write(robot.Render({{}, {10.0 * i, 180}}).image);
  }
  auto source = OpenFrameSource(path);
  ASSERT_TRUE(source.ok()) << source.status();
  const LandmarkDetector detector(PaperLandmarks(640, 480));
  Sequencer seq(detector);
  int n = 0;
  double last = -1;
  while (auto f = (*source)->Next()) {
    EXPECT_GT(f->t, last);
    last = f->t;
    seq.Add(f->t, f->image);
    ++n;
  }
  EXPECT_EQ(n, 10);
  auto r = seq.Finish(0, last, 10);
  ASSERT_TRUE(r.ok()) << r.status();
  // JPEG compression moves the colours a little; the angles stay within a couple of degrees.
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(r->sequence.angles[0][k], 10.0 * k, 2.0) << k;
}

TEST(FrameSource, OpeningFailuresSayWhat) {
  auto missing = OpenFrameSource("/nonexistent/run.avi");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(missing.status().message().find("no such file"), absl::string_view::npos);
  EXPECT_EQ(OpenFrameSource("/tmp/none-%d.png").status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(OpenFrameSource("firewire:x").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(OpenFrameSource("").status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace oldex::robotd
