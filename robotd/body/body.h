// body.h — a robot's servos with a lifecycle, as ROS 2 managed nodes have one:
//
//   unconfigured --Configure--> inactive --Activate--> active
//        ^                        |   ^                  |
//        +--------Cleanup---------+   +----Deactivate----+
//
// Configure opens the serial line (or, for a virtual body without a device, starts RCB-1
// board emulators on a pseudo-terminal in the process) and checks that every board of the joint
// map answers; Activate lets commands through; Deactivate refuses them again (a command in
// flight finishes); Cleanup closes the line.  A transition from the wrong state is
// FAILED_PRECONDITION naming the state, and so is Perform unless active.
//
// Thread safety: Perform and the transitions may be called from different threads; they are
// serialised.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include "absl/status/statusor.h"
#include "robotd/body/joint_map.h"
#include "robotd/body/performer.h"
#include "robotd/serial/rcb1_emulator.h"

namespace oldex::robotd {

enum class LifecycleState { kUnconfigured, kInactive, kActive };
const char* LifecycleName(LifecycleState s);

struct BodyOptions {
  std::string serial;  // the RCB-1 line; empty = emulated boards (virtual bodies)
  bool dtr_low = true;
  JointMap joints = JointMap::Defaults();
  // Emulated boards only: their clock runs `time_scale` times faster than the wall clock, and
  // their servos settle off target by `servo_error`.
  double time_scale = 1;
  rcb1::Rcb1Emulator::ServoError servo_error;
};

class Body {
 public:
  explicit Body(BodyOptions options) : options_(std::move(options)) {}

  absl::Status Configure();
  absl::Status Activate();
  absl::Status Deactivate();
  absl::Status Cleanup();
  LifecycleState state() const;
  // The serial line in use (the emulator's pty for emulated boards); empty unless configured.
  std::string line() const;

  absl::StatusOr<behavior::JointSequence> Perform(const behavior::JointSequence& plan,
                                                  double frames_per_second,
                                                  const std::set<std::string>& lost);
  const JointMap& joints() const { return options_.joints; }

 private:
  absl::Status Expect(LifecycleState s, const char* transition) const;  // caller holds mu_

  const BodyOptions options_;
  mutable std::mutex mu_;
  LifecycleState state_ = LifecycleState::kUnconfigured;
  std::unique_ptr<rcb1::PtyRcb1> emulator_;
  std::unique_ptr<rcb1::Rcb1Driver> driver_;
  std::unique_ptr<Performer> performer_;
  std::string line_;
};

}  // namespace oldex::robotd
