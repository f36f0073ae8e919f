#include "common/behavior/servo_error.h"

#include <utility>
#include <vector>

namespace oldex::behavior {
namespace {

// Table I: (actual angle, error Δ) per joint, repeated angles averaged.
const std::vector<std::pair<double, double>>& TableOne(const std::string& joint) {
  static const std::vector<std::pair<double, double>> theta2 = {
      {0, 1.25}, {40, 2.35}, {90, 1.33}, {130, (5.91 + 5.0 + 6.74) / 3}};
  static const std::vector<std::pair<double, double>> theta3 = {
      {90, (2.64 + 3.3 + 0.22 + 2.43) / 4}, {140, 3.72}, {160, 0.43}};
  return joint == "theta2" ? theta2 : theta3;
}

}  // namespace

double TableOneDelta(const std::string& joint, double angle) {
  const auto& t = TableOne(joint);
  if (angle <= t.front().first) return t.front().second;
  if (angle >= t.back().first) return t.back().second;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (angle <= t[i].first) {
      const double w = (angle - t[i - 1].first) / (t[i].first - t[i - 1].first);
      return t[i - 1].second + w * (t[i].second - t[i - 1].second);
    }
  }
  return t.back().second;
}

}  // namespace oldex::behavior
