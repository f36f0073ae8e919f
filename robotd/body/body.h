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
// The serial line can go away under a configured body (a cable pulled, a USB adapter reset, an
// emulator killed): CheckLine, called every second by the daemon between commands, asks every
// board for its positions; when that or a Perform fails for the line, the line is closed and
// marked down, Perform answers UNAVAILABLE "serial line … is down" without touching it, and each
// CheckLine tries to open it again — at the same path, where the port returns — until the boards
// answer, and the body is as it was (same lifecycle state).
//
// Thread safety: Perform, CheckLine and the transitions may be called from different threads;
// they are serialised.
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
  // CheckLine: OK while the line works or once it works again; UNAVAILABLE with why while it
  // is down.  OK for an unconfigured body.
  absl::Status CheckLine();
  // The serial line in use (the emulator's pty for emulated boards); empty unless configured.
  std::string line() const;

  absl::StatusOr<behavior::JointSequence> Perform(const behavior::JointSequence& plan,
                                                  double frames_per_second,
                                                  const std::set<std::string>& lost);
  const JointMap& joints() const { return options_.joints; }

 private:
  absl::Status Expect(LifecycleState s, const char* transition) const;  // caller holds mu_
  // OpenLine opens `line` and checks every board; on success the driver and performer use it.
  absl::Status OpenLine(const std::string& line);  // caller holds mu_
  void LineDown(const absl::Status& why);          // caller holds mu_

  const BodyOptions options_;
  mutable std::mutex mu_;
  LifecycleState state_ = LifecycleState::kUnconfigured;
  std::unique_ptr<rcb1::PtyRcb1> emulator_;
  std::unique_ptr<rcb1::Rcb1Driver> driver_;
  std::unique_ptr<Performer> performer_;
  std::string line_;
  absl::Status line_down_;  // non-OK while the line is down: why
};

}  // namespace oldex::robotd
