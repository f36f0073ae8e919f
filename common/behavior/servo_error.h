// servo_error.h — the KHR-1's servo error as the paper measured it (Table I): how far a joint
// ends from the angle commanded.  The paper's simulator draws its error from it and a virtual
// robot's servos (oldex-robotd) miss their targets by it, so it lives with the behaviours,
// where both can use it without each other.
#pragma once

#include <string>

namespace oldex::behavior {

// TableOneDelta is Table I's error Δ (degrees) for joint "theta2" or "theta3" at `angle`,
// interpolated linearly between the measured angles and constant beyond them.
double TableOneDelta(const std::string& joint, double angle);

}  // namespace oldex::behavior
