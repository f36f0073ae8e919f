#include "common/context/example.h"

#include <cctype>
#include <cmath>

namespace oldex::context {

void Compensate(Example& e, const Frames& frames) {
  for (const auto& [source, names] : frames) {
    if (names.size() < 3) continue;
    // The last present frame seen so far: its index and value.
    int last = -1;
    double last_value = 0;
    // A source's names by frame are in the example's key order as well (theta2_01, theta2_02,
    // …): each is looked for just after the last one found.
    auto hint = e.values.begin();
    for (int i = 0; i < static_cast<int>(names.size()); ++i) {
      auto it = e.values.find(hint, names[i]);
      if (it == e.values.end()) continue;
      hint = std::next(it);
      const double* d = std::get_if<double>(&it->second);
      if (d == nullptr) break;  // symbols are not interpolated
      if (std::isnan(*d)) continue;
      const double v = *d;
      if (last >= 0 && i - last > 1) {
        const int f0 = PlaceOf(names[last]).frame, f1 = PlaceOf(names[i]).frame;
        for (int j = last + 1; j < i; ++j) {
          const double t = static_cast<double>(PlaceOf(names[j]).frame - f0) / (f1 - f0);
          e.values[names[j]] = last_value + t * (v - last_value);
        }
        hint = std::next(e.values.find(names[i]));  // the insertions moved the entries
      }
      last = i;
      last_value = v;
    }
  }
}

}  // namespace oldex::context
