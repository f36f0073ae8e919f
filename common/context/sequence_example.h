// sequence_example.h — a joint-angle sequence as OLDEX's example: one named attribute per joint
// and frame ("theta2_01" … "theta3_15", docs/architecture.md#attribute-names).
//
//   context::Example e = ToExample(s);   // {"theta2_01": ..., "theta3_15": ...}
#pragma once

#include "common/behavior/joint_sequence.h"
#include "common/context/example.h"

namespace oldex::context {

// ToExample flattens a sequence; a missing (NaN) angle is left out, so it is missing.
Example ToExample(const behavior::JointSequence& s);

}  // namespace oldex::context
