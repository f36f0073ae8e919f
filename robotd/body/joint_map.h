// joint_map.h — which servo moves which joint of a sequence: joint → RCB-1 board and channel,
// with the sign and offset from the joint's angle (the sequences' convention: docs/robotd.md)
// to the servo's degrees, and software limits.
//
//   servo_deg = clamp(offset + sign · joint_deg, min_deg, max_deg),  0 ≤ min ≤ max ≤ 180
//
// File form (YAML, e.g. deploy/robotd/khr1-joints.yaml):
//   joints:
//     theta2: {board: 0, channel: 7, sign: 1, offset: 0, min: 0, max: 180}
//     theta3: {board: 0, channel: 9, sign: 1, offset: 0, min: 0, max: 180}
// Channels are 1..12 as in the channel map of docs/rcb1.md §2.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace YAML {
class Node;
}

namespace oldex::robotd {

struct JointChannel {
  std::string joint;
  int board = 0;
  int channel = 1;  // 1..12
  double sign = 1;  // +1 or −1
  double offset = 0;
  double min_deg = 0, max_deg = 180;

  double ToServo(double joint_deg) const;
  double FromServo(double servo_deg) const;
};

class JointMap {
 public:
  // Defaults: the right arm of a KHR-1 — theta2 (shoulder) on board 0 channel 7, theta3 (elbow)
  // on board 0 channel 9 — with servo degrees equal to the joint's.  A real robot needs its
  // calibration (sign and offset measured on the robot: no source gives them, docs/rcb1.md §2).
  static JointMap Defaults();
  // FromYaml reads a `joints:` mapping.  INVALID_ARGUMENT naming the joint and field.
  static absl::StatusOr<JointMap> FromYaml(const YAML::Node& joints);
  static absl::StatusOr<JointMap> Load(const std::string& path);

  const std::vector<JointChannel>& joints() const { return joints_; }
  const JointChannel* Find(const std::string& joint) const;
  std::vector<int> boards() const;  // the boards used, sorted

 private:
  std::vector<JointChannel> joints_;
};

}  // namespace oldex::robotd
