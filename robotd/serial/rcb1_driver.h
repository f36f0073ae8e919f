// rcb1_driver.h — a KHR-1's RCB-1 boards on one serial line: each command written, its reply
// awaited within the command's limit (30 ms, 10 ms for FB/F9) and checked; on a timeout, a
// short reply or a bad checksum the driver waits 10 ms, flushes its input and sends again, up
// to `tries` times in all (docs/rcb1.md §1.1).
//
//   auto port = SerialPort::Open("/dev/ttyUSB0", {});
//   Rcb1Driver khr1(*std::move(port));
//   khr1.SetPositions(0, 4, pose);
//
// Errors: INVALID_ARGUMENT for bad arguments (nothing sent); UNAVAILABLE when every try failed
// (the message says how, and how many tries).  Thread safety: none; one caller at a time.
#pragma once

#include <chrono>
#include <functional>

#include "robotd/serial/rcb1_protocol.h"
#include "robotd/serial/serial_port.h"

namespace oldex::robotd::rcb1 {

struct DriverOptions {
  int tries = 4;
  // Extra time on top of the protocol's reply limits (USB serial adapters add latency).
  std::chrono::milliseconds slack{20};
};

class Rcb1Driver {
 public:
  explicit Rcb1Driver(SerialPort port, DriverOptions options = {})
      : port_(std::move(port)), options_(options) {}

  absl::Status SetPositions(int board, int speed, const Positions& positions);
  absl::StatusOr<Positions> GetPositions(int board);
  absl::Status SetHome(int board);
  absl::StatusOr<Positions> GetHome(int board);
  absl::Status WriteMotionPosition(int board, int motion, int position, int speed,
                                   const Positions& positions);
  absl::Status SetMotionCount(int board, int motion, int count);
  // PlayMotion starts stored motion `motion` on every board in `boards` (a motion spans both
  // boards of a KHR-1, so it must be played on each).
  absl::Status PlayMotion(const std::vector<int>& boards, int motion);

  std::uint64_t retries() const { return retries_; }

 private:
  // Transact sends `request` and returns a reply that `check` accepts.
  absl::StatusOr<Packet> Transact(const Packet& request,
                                  const std::function<absl::Status(const Packet&)>& check);
  // TransactAck and ReadPositions send a request that the protocol built (its error, such as a
  // board id out of range, is returned unsent) and check its ACK or its positions.
  absl::Status TransactAck(const absl::StatusOr<Packet>& request, int board);
  absl::StatusOr<Positions> ReadPositions(const absl::StatusOr<Packet>& request, int board);

  SerialPort port_;
  DriverOptions options_;
  std::uint64_t retries_ = 0;
};

}  // namespace oldex::robotd::rcb1
