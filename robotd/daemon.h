// daemon.h — `oldex-robotd run`: one robot's daemon.  It keeps a RobotLink to the server
// (link/link_client.h) and does what it is told: perform a motion plan through the RCB-1
// driver (body/performer.h), observe a teacher through its camera — or, with a virtual body,
// through its own virtual camera facing the stage the server relays — and send the sequence up
// (motion/sequencer.h), lose joints when an experiment damages it.
//
// With `virtual_body` and no serial device, the RCB-1 boards are an emulator on a real
// pseudo-terminal inside the process (serial/rcb1_emulator.h), so the virtual robot is driven
// through the same serial code as a real one; its servos settle off their targets by the
// robot's servo error (Table I magnitudes, common/behavior/servo_error.h).
#pragma once

#include <map>
#include <string>

#include "absl/status/statusor.h"
#include "common/net/channel.h"
#include "common/sim/virtual_robot.h"
#include "common/util/exit_codes.h"
#include "robotd/body/joint_map.h"

namespace oldex::robotd {

// ServoErrorOptions: a virtual servo settles at target + sign·scale·Δ + u·noise·Δ, Δ = Table I's
// error for the joint at that angle, u uniform in [−1, 1] per move (the paper's per-instance
// error); sign is +1 (one-sided accumulation, as the paper's runs) unless set per joint.
struct ServoErrorOptions {
  double scale = 1;
  double noise = 1;
  std::uint64_t seed = 1;
  std::map<std::string, double> sign;
};

struct DaemonConfig {
  std::string robot_id;
  std::string server = "127.0.0.1:50051";
  std::string session;
  std::string camera;  // a frame source (camera/frame_source.h); unused with a virtual body
  std::string serial;  // RCB-1 device; empty with a virtual body = the in-process emulator
  bool dtr_low = true;
  bool virtual_body = false;
  double time_scale = 1;  // virtual bodies: run this many times faster than real time
  JointMap joints = JointMap::Defaults();
  ServoErrorOptions servo_error;
  sim::RenderOptions render;  // the virtual camera's noise and blur
  std::size_t buffer_limit = 4096;
  net::ClientSecurity security;  // tls.{ca,cert,key,server_name}, allow_insecure
  std::string token_file;        // the robot's token (else $OLDEX_TOKEN)
};

// LoadDaemonConfig reads robot.yaml (deploy/robotd/robot.yaml documents every key) over `base`:
// the keys the file has replace base's settings, the others keep them.  Unknown keys and bad
// values are INVALID_ARGUMENT naming the key.
absl::StatusOr<DaemonConfig> LoadDaemonConfig(const std::string& path, DaemonConfig base = {});

// CheckDaemonConfig: what run needs (robot id and session name by the server's rule, a body, a
// camera unless virtual, a server address with a valid port), and TLS files and a token that can
// be used.
absl::Status CheckDaemonConfig(const DaemonConfig& config);

// RunDaemon runs until SIGINT or SIGTERM (which the caller has blocked in every thread), or
// until the server refuses this robot for good (LinkClient::refusal: a session that does not
// exist, a bad token).  Once started it prints "running as ROBOT_ID" on stdout.  It logs why it
// stopped and returns the exit code: 0 after a signal, 1 refused by the server, 2 a bad
// configuration, 3 a serial line or camera that cannot be opened or started.
util::ExitCode RunDaemon(const DaemonConfig& config);

}  // namespace oldex::robotd
