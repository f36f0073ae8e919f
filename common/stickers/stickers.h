// stickers.h — the paper's coloured stickers (§3.2.1): twelve landmarks, arm stickers then leg
// stickers, in six saturated colours used once on the arms and once on the legs.  What the
// virtual robot paints (common/sim) and what vision looks for (robotd/vision) are both read
// from here, so neither depends on the other.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace oldex::stickers {

struct Colour {
  std::string name;
  std::uint8_t b, g, r;  // as painted
  double hue;            // its hue centre in OpenCV's units (degrees / 2, 0..180)
};

// Colours: red, green, blue, yellow, magenta, cyan — well separated hues.
const std::vector<Colour>& Colours();

// LandmarkNames: left_shoulder, left_elbow, left_hand, right_shoulder, right_elbow, right_hand,
// then the same of the legs (hip, knee, foot).  Landmark i wears ColourOf(i).
const std::vector<std::string>& LandmarkNames();
inline constexpr std::size_t kArmLandmarks = 6;  // the first six are the arms'

// ColourOf: the colour of landmark i (i % 6).
const Colour& ColourOf(std::size_t landmark);

}  // namespace oldex::stickers
