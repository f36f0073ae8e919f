#include "common/behavior/catalog.h"

#include <cmath>

namespace oldex::behavior {
namespace {

constexpr int kFrames = 15;
constexpr double kPi = 3.14159265358979323846;

// Ramp from a to b over frames [f0, f1] (0-based), holding outside.
double Ramp(int f, int f0, int f1, double a, double b) {
  if (f <= f0) return a;
  if (f >= f1) return b;
  return a + (b - a) * static_cast<double>(f - f0) / (f1 - f0);
}

std::vector<double> Frames(double (*fn)(int)) {
  std::vector<double> v(kFrames);
  for (int f = 0; f < kFrames; ++f) v[f] = fn(f);
  return v;
}

std::vector<BehaviorTemplate> Make() {
  std::vector<BehaviorTemplate> b;
  b.push_back({"waving", Frames([](int f) { return Ramp(f, 0, 4, 0, 130); }), Frames([](int f) {
                 return f < 5 ? 90.0 : 125 + 35 * std::sin(kPi * (f - 5) / 2.5);
               })});
  b.push_back({"hail_cab", Frames([](int f) { return Ramp(f, 0, 7, 0, 130); }),
               Frames([](int) { return 160.0; })});
  b.push_back({"cheer", Frames([](int f) { return Ramp(f, 0, 14, 40, 130); }),
               Frames([](int f) { return Ramp(f, 0, 14, 90, 140); })});
  b.push_back({"exercise",
               Frames([](int f) { return 65 - 65 * std::cos(2 * kPi * 2 * f / (kFrames - 1)); }),
               Frames([](int) { return 160.0; })});
  b.push_back({"flapping",
               Frames([](int f) { return 65 + 25 * std::sin(2 * kPi * 3 * f / (kFrames - 1)); }),
               Frames([](int) { return 140.0; })});
  auto weights_elbow = [](int f) { return 115 + 25 * std::sin(2 * kPi * 2 * f / (kFrames - 1)); };
  b.push_back({"weights", Frames([](int) { return 40.0; }), Frames(weights_elbow)});
  for (auto [name, frame] : {std::pair{"curl_early", 2}, {"curl_mid", 7}, {"curl_late", 12}}) {
    BehaviorTemplate c{name, Frames([](int) { return 40.0; }), Frames(weights_elbow)};
    c.theta3[static_cast<std::size_t>(frame)] = kCurlAngle;
    b.push_back(std::move(c));
  }
  return b;
}

}  // namespace

const std::vector<BehaviorTemplate>& PaperBehaviors() {
  static const std::vector<BehaviorTemplate> behaviors = Make();
  return behaviors;
}

}  // namespace oldex::behavior
