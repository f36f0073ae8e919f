#include "common/kinematics/arm.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace oldex::kinematics {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

double Normalise(double deg) {
  double d = std::fmod(deg, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

}  // namespace

Eigen::Matrix4d DhTransform(double theta_deg, double alpha_deg, double a, double d) {
  const double ct = std::cos(theta_deg * kDeg), st = std::sin(theta_deg * kDeg);
  const double ca = std::cos(alpha_deg * kDeg), sa = std::sin(alpha_deg * kDeg);
  Eigen::Matrix4d m;
  m << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,   //
      0, sa, ca, d,                    //
      0, 0, 0, 1;
  return m;
}

Eigen::Vector3d ForwardKinematics(const ArmJoints& q, const ArmGeometry& g) {
  const Eigen::Matrix4d t = DhTransform(q.theta1_deg, 90, 0, g.d1) *
                            DhTransform(q.theta2_deg, 0, g.a2, 0) *
                            DhTransform(q.theta3_deg, 0, g.a3, 0);
  return t.block<3, 1>(0, 3);
}

std::vector<ArmJoints> InverseKinematics(const Eigen::Vector3d& hand, const ArmGeometry& g) {
  std::vector<ArmJoints> out;
  const double px = hand.x(), py = hand.y(), pz = hand.z() - g.d1;
  if (std::hypot(px, py) < 1e-12) return out;  // on the base axis: θ1 is free
  const double a2 = g.a2, a3 = g.a3;
  const double theta1 = std::atan2(py, px) / kDeg;
  for (double t1 : {theta1, theta1 + 180}) {  // Eq. (3)
    const double c1 = std::cos(t1 * kDeg), s1 = std::sin(t1 * kDeg);
    const double r = px * c1 + py * s1;  // negative for the turned-around solution
    const double c3 = (r * r + pz * pz - a2 * a2 - a3 * a3) / (2 * a2 * a3);  // Eq. (7)
    if (c3 < -1 - 1e-12 || c3 > 1 + 1e-12) return {};                         // out of reach
    const double c3c = std::clamp(c3, -1.0, 1.0);
    for (double sign : {1.0, -1.0}) {
      const double s3 = sign * std::sqrt(1 - c3c * c3c);
      const double k = c3c * a3 + a2, den = r * r + pz * pz;
      const double s2 = (k * pz - s3 * a3 * r) / den;  // Eq. (4), corrected
      const double c2 = (k * r + s3 * a3 * pz) / den;  // Eq. (5)
      ArmJoints q{Normalise(t1), Normalise(std::atan2(s2, c2) / kDeg),
                  Normalise(std::atan2(s3, c3c) / kDeg)};  // Eqs. (6), (8)
      const bool seen = std::any_of(out.begin(), out.end(), [&](const ArmJoints& o) {
        return std::abs(o.theta1_deg - q.theta1_deg) < 1e-9 &&
               std::abs(o.theta2_deg - q.theta2_deg) < 1e-9 &&
               std::abs(o.theta3_deg - q.theta3_deg) < 1e-9;
      });
      if (!seen) out.push_back(q);
    }
  }
  return out;
}

double ElbowInterior(double theta3_relative_deg) {
  return 180 - std::abs(Normalise(theta3_relative_deg));
}

std::optional<double> ShoulderFromLandmarks(const Eigen::Vector2d& shoulder,
                                            const Eigen::Vector2d& elbow) {
  const Eigen::Vector2d upper = elbow - shoulder;
  const double a2 = upper.norm();
  if (a2 < 1e-9) return std::nullopt;
  // Image y grows downwards, so "down" is (0, 1).
  return std::acos(std::clamp(upper.y() / a2, -1.0, 1.0)) / kDeg;
}

std::optional<ArmObservation> ArmFromLandmarks(const Eigen::Vector2d& shoulder,
                                               const Eigen::Vector2d& elbow,
                                               const Eigen::Vector2d& hand) {
  const Eigen::Vector2d upper = elbow - shoulder, fore = hand - elbow;
  const double a2 = upper.norm(), a3 = fore.norm();
  if (a2 < 1e-9 || a3 < 1e-9) return std::nullopt;
  ArmObservation o;
  o.a2 = a2;
  o.a3 = a3;
  o.theta2_deg = *ShoulderFromLandmarks(shoulder, elbow);
  o.theta3_deg = std::acos(std::clamp((-upper).dot(fore) / (a2 * a3), -1.0, 1.0)) / kDeg;
  return o;
}

}  // namespace oldex::kinematics
