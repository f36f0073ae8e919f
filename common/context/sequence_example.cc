#include "common/context/sequence_example.h"

#include <cmath>

namespace oldex::context {

Example ToExample(const behavior::JointSequence& s) {
  Example e;
  e.label = s.label;
  std::size_t n = 0;
  for (const auto& frames : s.angles) n += frames.size();
  e.values.reserve(n);
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    for (std::size_t f = 0; f < s.angles[j].size(); ++f) {
      if (!std::isnan(s.angles[j][f])) {
        // A joint's frames come in name order: the hint makes each insertion O(1) then.
        e.values.insert_or_assign(e.values.end(),
                                  behavior::AttributeName(s.joints[j], static_cast<int>(f) + 1),
                                  s.angles[j][f]);
      }
    }
  }
  return e;
}

}  // namespace oldex::context
