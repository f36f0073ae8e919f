#include "robotd/serial/rcb1_protocol.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace oldex::robotd::rcb1 {
namespace {

absl::Status CheckBoard(int board) {
  if (board < 0 || board > kMaxBoardId) {
    return absl::InvalidArgumentError(absl::StrFormat("board id %d is outside 0..31", board));
  }
  return absl::OkStatus();
}

absl::Status CheckPositions(const Positions& p) {
  for (int c = 0; c < kChannels; ++c) {
    if (p[static_cast<std::size_t>(c)] > 180) {
      return absl::InvalidArgumentError(
          absl::StrFormat("channel %d position %d is outside 0..180 degrees", c + 1,
                          p[static_cast<std::size_t>(c)]));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckSpeed(int speed) {
  if (speed < 0 || speed > kMaxSpeed) {
    return absl::InvalidArgumentError(absl::StrFormat("speed %d is outside 0..7", speed));
  }
  return absl::OkStatus();
}

Packet Seal(Packet p) {
  p.push_back(Checksum(p));
  return p;
}

std::string Hex(std::span<const std::uint8_t> b) {
  std::string s;
  for (std::uint8_t x : b) s += absl::StrFormat("%s%02X", s.empty() ? "" : " ", x);
  return s;
}

}  // namespace

std::optional<CommandInfo> Info(std::uint8_t command) {
  switch (command) {
    case kSetId:
      return CommandInfo{4, 2, 30, true};
    case kGetId:
      return CommandInfo{2, 2, 30, false};
    case kSetPositions:
      return CommandInfo{16, 2, 30, true};
    case kGetPositions:
    case kGetHome:
      return CommandInfo{3, 14, 30, false};
    case kSetHome:
      return CommandInfo{3, 2, 10, true};
    case kWriteMotionPosition:
      return CommandInfo{18, 2, 10, true};
    case kReadMotionPosition:
      return CommandInfo{5, 15, 30, false};
    case kSetMotionCount:
      return CommandInfo{5, 2, 30, true};
    case kGetMotionCount:
      return CommandInfo{4, 3, 30, false};
    case kPlayMotion:
      return CommandInfo{4, 2, 30, true};
    default:
      return std::nullopt;
  }
}

std::uint8_t Checksum(std::span<const std::uint8_t> bytes) {
  unsigned sum = 0;
  for (std::uint8_t b : bytes) sum += b;
  return static_cast<std::uint8_t>(sum & 0x7F);
}

absl::StatusOr<Packet> SetPositions(int board, int speed, const Positions& positions) {
  if (auto s = CheckBoard(board); !s.ok()) return s;
  if (auto s = CheckSpeed(speed); !s.ok()) return s;
  if (auto s = CheckPositions(positions); !s.ok()) return s;
  Packet p{kSetPositions, static_cast<std::uint8_t>(board), static_cast<std::uint8_t>(speed)};
  p.insert(p.end(), positions.begin(), positions.end());
  return Seal(std::move(p));
}

absl::StatusOr<Packet> WriteMotionPosition(int board, int motion, int position, int speed,
                                           const Positions& positions) {
  if (auto s = CheckBoard(board); !s.ok()) return s;
  if (auto s = CheckSpeed(speed); !s.ok()) return s;
  if (auto s = CheckPositions(positions); !s.ok()) return s;
  if (motion < 0 || motion >= kMotions || position < 0 || position >= kMotionPositions) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "motion %d position %d: motions are 0..39, positions 0..99", motion, position));
  }
  Packet p{kWriteMotionPosition, static_cast<std::uint8_t>(board),
           static_cast<std::uint8_t>(motion), static_cast<std::uint8_t>(position),
           static_cast<std::uint8_t>(speed)};
  p.insert(p.end(), positions.begin(), positions.end());
  return Seal(std::move(p));
}

absl::StatusOr<Packet> SetMotionCount(int board, int motion, int count) {
  if (auto s = CheckBoard(board); !s.ok()) return s;
  if (motion < 0 || motion >= kMotions || count < 0 || count > kMotionPositions) {
    return absl::InvalidArgumentError(
        absl::StrFormat("motion %d count %d: motions are 0..39, counts 0..100", motion, count));
  }
  return Seal({kSetMotionCount, static_cast<std::uint8_t>(board), static_cast<std::uint8_t>(motion),
               static_cast<std::uint8_t>(count)});
}

namespace {

// BoardRequest is the request of `command` to `board`, followed by `args`.
absl::StatusOr<Packet> BoardRequest(std::uint8_t command, int board, Packet args = {}) {
  if (auto s = CheckBoard(board); !s.ok()) return s;
  Packet p{command, static_cast<std::uint8_t>(board)};
  p.insert(p.end(), args.begin(), args.end());
  return Seal(std::move(p));
}

}  // namespace

absl::StatusOr<Packet> GetPositions(int board) { return BoardRequest(kGetPositions, board); }
absl::StatusOr<Packet> SetHome(int board) { return BoardRequest(kSetHome, board); }
absl::StatusOr<Packet> GetHome(int board) { return BoardRequest(kGetHome, board); }
absl::StatusOr<Packet> PlayMotion(int board, int motion) {
  if (motion < 0 || motion >= kMotions) {
    return absl::InvalidArgumentError(absl::StrFormat("motion %d is outside 0..39", motion));
  }
  return BoardRequest(kPlayMotion, board, {static_cast<std::uint8_t>(motion)});
}
Packet GetBoardId() { return Seal({kGetId}); }

absl::Status CheckAck(std::span<const std::uint8_t> reply, int board) {
  if (reply.size() != 2 || reply[0] != board || reply[1] != kAck) {
    return absl::DataLossError(absl::StrFormat("expected ACK [%02X 06] from board %d, got [%s]",
                                               board, board, Hex(reply)));
  }
  return absl::OkStatus();
}

absl::StatusOr<Positions> ParsePositions(std::span<const std::uint8_t> reply, int board) {
  if (reply.size() != 2 + kChannels || reply[0] != board) {
    return absl::DataLossError(absl::StrFormat(
        "expected a 14-byte positions reply from board %d, got [%s]", board, Hex(reply)));
  }
  if (Checksum(reply.first(reply.size() - 1)) != reply.back()) {
    return absl::DataLossError(absl::StrFormat("bad checksum in positions reply [%s]", Hex(reply)));
  }
  Positions p;
  for (int c = 0; c < kChannels; ++c)
    p[static_cast<std::size_t>(c)] = reply[1 + static_cast<std::size_t>(c)];
  return p;
}

double SecondsPerDegree(int speed) {
  static const double kTable[] = {0.0028, 0.0030, 0.0032, 0.0034, 0.0036, 0.0038, 0.0086, 0.0178};
  return kTable[std::clamp(speed, 0, kMaxSpeed)];
}

int SpeedFor(double degrees, double seconds) {
  for (int speed = kMaxSpeed; speed > 0; --speed) {
    if (SecondsPerDegree(speed) * std::abs(degrees) <= seconds) return speed;
  }
  return 0;
}

}  // namespace oldex::robotd::rcb1
