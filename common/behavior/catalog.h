// catalog.h — the paper's nine behaviours (§4.1) as 15-frame angle templates of the arm's
// shoulder (theta2) and elbow (theta3), in degrees, within the angles of Table I
// (theta2 0–130, theta3 90–160).  The templates are ours: the paper describes each behaviour in
// words, not numbers.
//
//   waving      arm up, then the hand swings left and right (elbow oscillates)
//   hail_cab    hand all the way up and stop
//   cheer       hand moves upward
//   exercise    arm all the way up and down, twice
//   flapping    arm up and down in a limited range
//   weights     elbow curls in a short range
//   curl_early  weights, but one early frame (3) bent inward to a tighter angle
//   curl_mid    … frame 8
//   curl_late   … frame 13
#pragma once

#include <string>
#include <vector>

namespace oldex::behavior {

struct BehaviorTemplate {
  std::string name;
  std::vector<double> theta2;  // 15 frames
  std::vector<double> theta3;  // 15 frames
};

// PaperBehaviors returns the nine templates, in the order above.
const std::vector<BehaviorTemplate>& PaperBehaviors();

// kDriftSubset: the three behaviours of the paper's drift study (§5.5.1).
inline const std::vector<std::string> kDriftSubset = {"waving", "hail_cab", "cheer"};

// kCurlAngle is the tighter elbow angle of the curl behaviours' bent frame.
inline constexpr double kCurlAngle = 40.0;

}  // namespace oldex::behavior
