// angle_error — how far robotd's vision puts the arm's angles from the truth, on frames the
// virtual robot renders (issue: angle error versus ground truth on rendered data, mean and
// max).  Poses are drawn uniformly over Table I's ranges (θ2 0–130°, θ3 90–160°) plus the
// catalog's curl angle (θ3 40°), at three image conditions.
//
//   build/tests/bench/angle_error [--poses N] [--seed S]
#include <cstdio>
#include <random>

#include "CLI/CLI.hpp"
#include "common/behavior/catalog.h"
#include "common/kinematics/arm.h"
#include "common/sim/virtual_robot.h"
#include "robotd/vision/landmarks.h"

int main(int argc, char** argv) {
  int poses = 2000;
  std::uint64_t seed = 1;
  CLI::App app{"Angle error of landmark detection + kinematics against rendered ground truth."};
  app.add_option("--poses", poses, "poses per condition")->capture_default_str();
  app.add_option("--seed", seed, "random seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  using namespace oldex;
  const robotd::LandmarkDetector detector(robotd::PaperLandmarks(640, 480));
  struct Condition {
    const char* name;
    double noise;
    int blur;
  };
  std::printf("%-22s %6s %9s %9s %9s %9s %8s\n", "condition", "poses", "θ2 mean", "θ2 max",
              "θ3 mean", "θ3 max", "missing");
  for (const Condition c : {Condition{"clean", 0, 0}, Condition{"noise 4, blur 3", 4, 3},
                            Condition{"noise 8, blur 5", 8, 5}}) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> t2(0, 130), t3(90, 160), coin(0, 1);
    double s2 = 0, s3 = 0, m2 = 0, m3 = 0;
    int n = 0, missing = 0;
    for (int i = 0; i < poses; ++i) {
      const double a2 = t2(rng), a3 = coin(rng) < 0.1 ? behavior::kCurlAngle : t3(rng);
      const sim::VirtualRobot robot(
          {.noise_sigma = c.noise, .blur = c.blur, .seed = static_cast<std::uint64_t>(i)});
      const auto found = detector.Detect(robot.Render({{}, {a2, a3}}).image);
      if (!found[3] || !found[4] || !found[5]) {
        ++missing;
        continue;
      }
      const auto arm = kinematics::ArmFromLandmarks(
          {found[3]->x, found[3]->y}, {found[4]->x, found[4]->y}, {found[5]->x, found[5]->y});
      if (!arm) {
        ++missing;
        continue;
      }
      const double e2 = std::abs(arm->theta2_deg - a2), e3 = std::abs(arm->theta3_deg - a3);
      s2 += e2;
      s3 += e3;
      m2 = std::max(m2, e2);
      m3 = std::max(m3, e3);
      ++n;
    }
    std::printf("%-22s %6d %9.3f %9.3f %9.3f %9.3f %8d\n", c.name, poses, s2 / n, m2, s3 / n, m3,
                missing);
  }
  std::printf("(degrees; Table I's per-repetition error is 0.22-6.74 deg)\n");
  return 0;
}
