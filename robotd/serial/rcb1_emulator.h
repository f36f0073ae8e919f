// rcb1_emulator.h — RCB-1 boards in software, for tests and the virtual robot: the command
// table of docs/rcb1.md §1.2 byte for byte, servo state that moves at a
// speed-dependent rate, home poses and stored motions.
//
//   Rcb1Emulator boards({0, 1});
//   for (byte b : from_host) if (auto reply = boards.Feed(b)) send(*reply);
//
//   PtyRcb1 pty({0, 1});            // the same on a real pseudo-terminal
//   open(pty.path());               // what a driver opens as its serial port
//
// Framing: a byte that starts no known command is skipped, so the stream resynchronises on
// the next command byte (every command byte is >= 0xE8, data bytes <= 0xE2).  A request with a
// bad checksum, or for a board that is not there, gets no reply (as on a shared line).
// Thread safety: Rcb1Emulator none; PtyRcb1 is safe to call from any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "robotd/serial/rcb1_protocol.h"

namespace oldex::robotd::rcb1 {

class Rcb1Emulator {
 public:
  using Clock = std::function<double()>;  // seconds, monotonic
  // ServoError: how far from a commanded position (degrees) a servo settles, e.g. a virtual
  // robot's Table I error; none = exactly there.  The result is clamped to 0..180.
  using ServoError = std::function<double(int board, int channel, double target_deg)>;
  explicit Rcb1Emulator(std::vector<int> boards, Clock clock = {}, ServoError error = {});

  // Feed takes one byte from the host; when it completes a request, the reply (possibly
  // empty: no reply) is returned.
  std::optional<Packet> Feed(std::uint8_t byte);

  // Where board `board`'s servos are now (they move towards their targets over time).
  Positions Current(int board) const;
  int motion_count(int board, int motion) const;

 private:
  struct Servo {
    double from = 90, to = 90, start = 0, seconds_per_degree = 0;
    double At(double t) const;
  };
  struct Board {
    std::array<Servo, kChannels> servos;
    Positions home{};
    std::array<std::array<std::array<std::uint8_t, 1 + kChannels>, kMotionPositions>, kMotions>
        motions{};
    std::array<int, kMotions> counts{};
  };
  Packet Handle(const Packet& request);
  void MoveTo(int board, int speed, const std::uint8_t* positions);

  Clock clock_;
  ServoError error_;
  std::map<int, Board> boards_;
  Packet pending_;
};

class PtyRcb1 {
 public:
  explicit PtyRcb1(std::vector<int> boards, Rcb1Emulator::Clock clock = {},
                   Rcb1Emulator::ServoError error = {});
  ~PtyRcb1();
  PtyRcb1(const PtyRcb1&) = delete;
  PtyRcb1& operator=(const PtyRcb1&) = delete;

  bool ok() const { return master_ >= 0; }
  const std::string& path() const { return path_; }  // the slave side, e.g. /dev/pts/7

  // Faults for the next replies: drop `n` of them, or flip the checksum of `n` of them.
  void DropReplies(int n) { drop_ += n; }
  void CorruptReplies(int n) { corrupt_ += n; }
  Positions Current(int board);
  int motion_count(int board, int motion);
  std::uint64_t requests() const { return requests_; }

 private:
  void Run();

  std::mutex mu_;
  Rcb1Emulator emulator_;
  int master_ = -1;
  std::string path_;
  std::atomic<bool> stop_{false};
  std::atomic<int> drop_{0}, corrupt_{0};
  std::atomic<std::uint64_t> requests_{0};
  std::thread thread_;
};

}  // namespace oldex::robotd::rcb1
