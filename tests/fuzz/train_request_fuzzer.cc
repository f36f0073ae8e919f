// Fuzz target: request validation and sequence decoding.  Any bytes parsed as
// oldex.v1.TrainRequest are validated sequence by sequence as the server does (ToSequence
// against a fixed-joint session and an "any joints" one).  Properties: a sequence a fixed-joint
// session accepts, an "any joints" session accepts too; a sequence that passes converts to an
// OLDEX example with one attribute per joint and frame that has an angle, named
// JOINT_FF, holding that angle, which is finite.
#include <cmath>
#include <cstdint>
#include <variant>

#include "common/behavior/joint_sequence.h"
#include "common/context/sequence_example.h"
#include "server/sessions/convert.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/fuzz_init.h"

namespace {

oldex::v1::SessionConfig Config(bool any_joints) {
  oldex::v1::SessionConfig c;
  if (!any_joints) {
    c.add_joint_names("theta2");
    c.add_joint_names("theta3");
  }
  return *oldex::server::NormalizeConfig(c, {});
}

void CheckExample(const oldex::behavior::JointSequence& s) {
  const oldex::context::Example e = oldex::context::ToExample(s);
  FuzzRequire(e.label == s.label, "the example keeps the sequence's label");
  std::size_t angles = 0;
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    for (std::size_t f = 0; f < s.angles[j].size(); ++f) {
      const double a = s.angles[j][f];
      if (std::isnan(a)) continue;
      ++angles;
      const auto it =
          e.values.find(oldex::behavior::AttributeName(s.joints[j], static_cast<int>(f) + 1));
      FuzzRequire(it != e.values.end(), "every angle is an attribute JOINT_FF");
      const double* v = std::get_if<double>(&it->second);
      FuzzRequire(v != nullptr && *v == a, "the attribute holds the angle");
      FuzzRequire(std::isfinite(*v), "an accepted angle is finite");
    }
  }
  FuzzRequire(e.values.size() == angles, "one attribute per angle, no other");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const oldex::v1::SessionConfig fixed = Config(false), any = Config(true);
  oldex::v1::TrainRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  for (const oldex::v1::JointSequence& s : request.sequences()) {
    auto in_fixed = oldex::server::ToSequence(s, fixed, {}, "sequences[0]", true);
    auto in_any = oldex::server::ToSequence(s, any, {}, "sequences[0]", true);
    FuzzRequire(!in_fixed.ok() || in_any.ok(),
                "a sequence a fixed-joint session accepts, an any-joints session accepts");
    if (in_any.ok()) FuzzAccepted();
    if (in_fixed.ok()) CheckExample(*in_fixed);
    if (in_any.ok()) CheckExample(*in_any);
  }
  return 0;
}
