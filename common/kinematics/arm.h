// arm.h — the arm kinematics of the paper (§3.2.2, Fig. 3, Eqs. (1)–(8)), in Eigen.
// Angles are in degrees at this API.
//
// Two uses:
//  1. Vision (mid-level motion): ArmFromLandmarks turns the image centres of the shoulder,
//     elbow and hand stickers into segment lengths A2, A3 and the joint angles θ2, θ3 that
//     sequences carry.  Image coordinates: x to the right, y down (OpenCV).  θ2 is the angle
//     between "straight down" and the upper arm (shoulder→elbow): 0 = arm hanging, 90 =
//     horizontal, 180 = straight up.  θ3 is the interior angle at the elbow between the upper
//     arm and the forearm: 180 = straight arm.  These match the ranges of the paper's Table I
//     (θ2 0–130°, θ3 90–160°).
//  2. Motion planning: a three-joint arm — base yaw θ1 about z, shoulder θ2 and elbow θ3 in the
//     vertical plane — with Denavit–Hartenberg links (Eq. (1)): link 1 (θ1, α = 90°, a = 0,
//     d = d1), link 2 (θ2, α = 0, a = a2), link 3 (θ3, α = 0, a = a3).  Here θ2 is measured from
//     the horizontal and θ3 is the relative elbow angle (0 = straight), as DH has it;
//     ElbowInterior() converts.
//
// Departure from the paper, with evidence: Eqs. (4) and (6) as printed are inconsistent with
// (5) and (7) — (4) has (S3·a3 + a2) where (C3·a3 + a2) belongs, and (6)'s numerator has
// +S3·a3·r where (4) has −S3·a3·r.  We solve with the consistent forms,
//   r = Px·C1 + Py·S1,  C3 = (r² + Pz² − a2² − a3²) / (2·a2·a3),  S3 = ±√(1 − C3²),
//   S2 = ((C3·a3 + a2)·Pz − S3·a3·r) / (r² + Pz²),  C2 = ((C3·a3 + a2)·r + S3·a3·Pz) / (r² + Pz²),
// θ2 = atan2(S2, C2), θ3 = atan2(S3, C3), θ1 = atan2(Py, Px) or that + 180° (Eq. (3)); the
// tests check FK(IK(p)) = p for every solution, which the printed forms fail.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace oldex::kinematics {

// DhTransform is Eq. (1): the homogeneous transform of one DH link.
Eigen::Matrix4d DhTransform(double theta_deg, double alpha_deg, double a, double d);

struct ArmGeometry {
  double d1 = 0;  // shoulder height above the base frame's origin
  double a2 = 1;  // upper arm
  double a3 = 1;  // forearm
};

struct ArmJoints {
  double theta1_deg = 0;  // base yaw
  double theta2_deg = 0;  // shoulder, from the horizontal
  double theta3_deg = 0;  // elbow, relative (0 = straight)
};

// ForwardKinematics: the hand's position, the product of the three links' transforms.
Eigen::Vector3d ForwardKinematics(const ArmJoints& q, const ArmGeometry& g);

// InverseKinematics: every joint solution reaching `hand` (θ1 and θ1 + 180°, elbow up and
// down; duplicates removed), angles in (−180, 180].  Empty when the point is out of reach or
// on the base axis (θ1 undefined).
std::vector<ArmJoints> InverseKinematics(const Eigen::Vector3d& hand, const ArmGeometry& g);

// ElbowInterior converts a relative elbow angle (0 = straight) to the interior angle at the
// elbow that sequences carry (180 = straight).
double ElbowInterior(double theta3_relative_deg);

// What vision measures of one arm in one frame.
struct ArmObservation {
  double a2 = 0, a3 = 0;  // segment lengths, pixels
  double theta2_deg = 0;  // from hanging straight down, 0..180 (unsigned)
  double theta3_deg = 0;  // interior elbow angle
};

// ShoulderFromLandmarks: θ2 alone, from the shoulder and elbow centres (an arm whose forearm is
// lost still has one); nullopt when they coincide.
std::optional<double> ShoulderFromLandmarks(const Eigen::Vector2d& shoulder,
                                            const Eigen::Vector2d& elbow);

// ArmFromLandmarks: nullopt when two of the centres coincide (an angle is then undefined).
std::optional<ArmObservation> ArmFromLandmarks(const Eigen::Vector2d& shoulder,
                                               const Eigen::Vector2d& elbow,
                                               const Eigen::Vector2d& hand);

}  // namespace oldex::kinematics
