// rcb1_protocol.h — the Kondo RCB-1 board protocol (KHR-1), byte for byte, as pinned down in
// docs/rcb1.md §1.  No I/O here: packets built and replies checked.
//
//   Packet p = SetPositions(0, 3, positions);      // FD 00 03 CH1..CH12 CHK
//   absl::Status s = CheckAck(reply, 0);           // [ID, 06]
//
// A packet is CMD [ID] params… CHK with no header and no length; each command has a fixed
// request and reply length (Info()).  CHK = (sum of the earlier bytes) & 0x7F; a reply's
// checksum covers the reply's bytes only.  Positions are one byte per channel, 0..180 degrees
// (90 = 0x5A); speed 0 (fastest) .. 7 (slowest).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace oldex::robotd::rcb1 {

inline constexpr int kChannels = 12;
inline constexpr std::uint8_t kAck = 0x06;
inline constexpr int kMaxBoardId = 31;
inline constexpr int kMotions = 40;           // per board
inline constexpr int kMotionPositions = 100;  // per motion
inline constexpr int kMaxSpeed = 7;           // the slowest

using Packet = std::vector<std::uint8_t>;
using Positions = std::array<std::uint8_t, kChannels>;

enum Command : std::uint8_t {
  kSetId = 0xFF,  // followed by 0x5A
  kGetId = 0xFE,
  kSetPositions = 0xFD,
  kGetPositions = 0xFC,
  kSetHome = 0xFB,
  kGetHome = 0xFA,
  kWriteMotionPosition = 0xF9,
  kReadMotionPosition = 0xF8,
  kSetMotionCount = 0xF7,
  kGetMotionCount = 0xF6,
  kPlayMotion = 0xEF,
};

// CommandInfo: a command's request and reply lengths (checksum included) and reply limit.
struct CommandInfo {
  int request_bytes;
  int reply_bytes;
  int reply_timeout_ms;  // 30 ms, 10 ms for FB and F9
  bool reply_is_ack;     // [ID, ACK] rather than [ID, data…, CHK]
};
// Info: the command's row of the table, or nullopt for a byte that starts no known command.
std::optional<CommandInfo> Info(std::uint8_t command);

std::uint8_t Checksum(std::span<const std::uint8_t> bytes);

// Requests.  `board` 0..31, `speed` 0..7, positions 0..180 (checked: INVALID_ARGUMENT).
absl::StatusOr<Packet> SetPositions(int board, int speed, const Positions& positions);
absl::StatusOr<Packet> WriteMotionPosition(int board, int motion, int position, int speed,
                                           const Positions& positions);
absl::StatusOr<Packet> SetMotionCount(int board, int motion, int count);
absl::StatusOr<Packet> GetPositions(int board);
absl::StatusOr<Packet> SetHome(int board);
absl::StatusOr<Packet> GetHome(int board);
absl::StatusOr<Packet> PlayMotion(int board, int motion);
Packet GetBoardId();

// Servo timing, the heuristic of docs/rcb1.md §1.3 (not measured on a robot): seconds per
// degree at speed codes 0 (fastest) .. 7, and the slowest code that moves `degrees` within
// `seconds` (0 when even the fastest cannot).
double SecondsPerDegree(int speed);
int SpeedFor(double degrees, double seconds);

// Replies.  DATA_LOSS for a wrong length, board id or checksum, or a missing ACK.
absl::Status CheckAck(std::span<const std::uint8_t> reply, int board);
absl::StatusOr<Positions> ParsePositions(std::span<const std::uint8_t> reply, int board);

}  // namespace oldex::robotd::rcb1
