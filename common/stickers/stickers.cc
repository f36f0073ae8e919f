#include "common/stickers/stickers.h"

namespace oldex::stickers {

const std::vector<Colour>& Colours() {
  static const std::vector<Colour> colours = {
      {"red", 0, 0, 230, 0},       {"green", 0, 200, 0, 60},      {"blue", 230, 0, 0, 120},
      {"yellow", 0, 220, 230, 30}, {"magenta", 230, 0, 230, 150}, {"cyan", 230, 220, 0, 90},
  };
  return colours;
}

const std::vector<std::string>& LandmarkNames() {
  static const std::vector<std::string> names = {
      "left_shoulder", "left_elbow", "left_hand", "right_shoulder", "right_elbow", "right_hand",
      "left_hip",      "left_knee",  "left_foot", "right_hip",      "right_knee",  "right_foot",
  };
  return names;
}

const Colour& ColourOf(std::size_t landmark) { return Colours()[landmark % Colours().size()]; }

}  // namespace oldex::stickers
