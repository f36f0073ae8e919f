// Arm kinematics: Eq. (1) chained is the forward kinematics; every inverse-kinematics solution
// maps back to the point (FK(IK(p)) = p); vision angles from sticker centres.
#include "common/kinematics/arm.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <numbers>
#include <random>

namespace oldex::kinematics {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

TEST(DhTransform, IsARigidTransform) {
  const Eigen::Matrix4d t = DhTransform(30, 90, 2, 1);
  const Eigen::Matrix3d r = t.block<3, 3>(0, 0);
  EXPECT_TRUE((r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(r.determinant(), 1, 1e-12);
  EXPECT_NEAR(t(0, 3), 2 * std::cos(30 * kDeg), 1e-12);
  EXPECT_NEAR(t(2, 3), 1, 1e-12);
}

TEST(ForwardKinematics, MatchesTheClosedFormOfTheArm) {
  const ArmGeometry g{.d1 = 0.5, .a2 = 3, .a3 = 2};
  const ArmJoints q{.theta1_deg = 40, .theta2_deg = 25, .theta3_deg = -60};
  const Eigen::Vector3d p = ForwardKinematics(q, g);
  const double r = g.a2 * std::cos(25 * kDeg) + g.a3 * std::cos(-35 * kDeg);
  EXPECT_NEAR(p.x(), r * std::cos(40 * kDeg), 1e-12);
  EXPECT_NEAR(p.y(), r * std::sin(40 * kDeg), 1e-12);
  EXPECT_NEAR(p.z(), g.d1 + g.a2 * std::sin(25 * kDeg) + g.a3 * std::sin(-35 * kDeg), 1e-12);
}

TEST(InverseKinematics, EverySolutionReachesThePointForRandomPoses) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-179, 179), len(0.5, 3);
  int solutions = 0;
  for (int i = 0; i < 2000; ++i) {
    const ArmGeometry g{.d1 = len(rng) - 1, .a2 = len(rng), .a3 = len(rng)};
    const ArmJoints q{angle(rng), angle(rng), angle(rng)};
    const Eigen::Vector3d p = ForwardKinematics(q, g);
    if (std::hypot(p.x(), p.y()) < 1e-6) continue;
    const auto all = InverseKinematics(p, g);
    ASSERT_FALSE(all.empty()) << "pose " << i;
    for (const ArmJoints& s : all) {
      ASSERT_TRUE(ForwardKinematics(s, g).isApprox(p, 1e-9)) << "pose " << i;
      ++solutions;
    }
    // The original pose is among the solutions (up to the 360° wrap).
    bool found = false;
    for (const ArmJoints& s : all) {
      auto same = [](double a, double b) { return std::abs(std::remainder(a - b, 360.0)) < 1e-6; };
      found |= same(s.theta1_deg, q.theta1_deg) && same(s.theta2_deg, q.theta2_deg) &&
               same(s.theta3_deg, q.theta3_deg);
    }
    EXPECT_TRUE(found) << "pose " << i;
  }
  EXPECT_GT(solutions, 2000 * 3);  // θ1 two ways × elbow two ways, almost always
}

// The paper's Eq. (4) as printed, (S3·a3 + a2) in place of (C3·a3 + a2), misses the point:
// the reason arm.h uses the consistent form.
TEST(InverseKinematics, ThePrintedEquationFourDoesNotReachThePoint) {
  const ArmGeometry g{.d1 = 0, .a2 = 3, .a3 = 2};
  const ArmJoints q{.theta1_deg = 0, .theta2_deg = 30, .theta3_deg = 50};
  const Eigen::Vector3d p = ForwardKinematics(q, g);
  const double r = p.x(), pz = p.z(), c3 = std::cos(50 * kDeg), s3 = std::sin(50 * kDeg);
  const double den = std::pow(c3 * g.a3 + g.a2, 2) + s3 * s3 * g.a3 * g.a3;
  const double s2_printed = ((s3 * g.a3 + g.a2) * pz - s3 * g.a3 * r) / den;
  const double c2 = ((c3 * g.a3 + g.a2) * r + s3 * g.a3 * pz) / den;
  const ArmJoints printed{0, std::atan2(s2_printed, c2) / kDeg, 50};
  EXPECT_GT((ForwardKinematics(printed, g) - p).norm(), 0.1);
  const auto ours = InverseKinematics(p, g);
  ASSERT_FALSE(ours.empty());
  for (const ArmJoints& s : ours) EXPECT_TRUE(ForwardKinematics(s, g).isApprox(p, 1e-9));
}

TEST(InverseKinematics, OutOfReachAndOnTheAxisHaveNoSolution) {
  const ArmGeometry g{.d1 = 0, .a2 = 1, .a3 = 1};
  EXPECT_TRUE(InverseKinematics({3, 0, 0}, g).empty());
  EXPECT_TRUE(InverseKinematics({0, 0, 1}, g).empty());
  EXPECT_TRUE(InverseKinematics({0.01, 0, 0}, {.d1 = 0, .a2 = 2, .a3 = 0.5}).empty());  // too near
  EXPECT_EQ(InverseKinematics({2, 0, 0}, g).size(), 2u);  // straight arm, both ways round
}

TEST(ArmFromLandmarks, RecoversLengthsAndTheSequenceAngles) {
  const Eigen::Vector2d shoulder(320, 200);
  // Upper arm 60 px raised 40° from hanging (image y down), forearm 50 px bent to interior 140°.
  for (double t2 : {0.0, 40.0, 90.0, 130.0}) {
    for (double t3 : {90.0, 140.0, 160.0, 180.0}) {
      const double up = t2 * kDeg;
      const Eigen::Vector2d elbow = shoulder + 60 * Eigen::Vector2d(std::sin(up), std::cos(up));
      const double fore = up + (180 - t3) * kDeg;  // turn further by the exterior angle
      const Eigen::Vector2d hand = elbow + 50 * Eigen::Vector2d(std::sin(fore), std::cos(fore));
      const auto o = ArmFromLandmarks(shoulder, elbow, hand);
      ASSERT_TRUE(o.has_value());
      EXPECT_NEAR(o->a2, 60, 1e-9);
      EXPECT_NEAR(o->a3, 50, 1e-9);
      EXPECT_NEAR(o->theta2_deg, t2, 1e-6) << t2 << "/" << t3;
      EXPECT_NEAR(o->theta3_deg, t3, 1e-6) << t2 << "/" << t3;
    }
  }
  EXPECT_FALSE(ArmFromLandmarks(shoulder, shoulder, {1, 2}).has_value());
}

TEST(ElbowInterior, StraightIs180) {
  EXPECT_DOUBLE_EQ(ElbowInterior(0), 180);
  EXPECT_DOUBLE_EQ(ElbowInterior(-40), 140);
  EXPECT_DOUBLE_EQ(ElbowInterior(90), 90);
}

}  // namespace
}  // namespace oldex::kinematics
