// serial_port.h — a POSIX serial line (termios): raw 8N1 at a given baud, DTR held low if asked
// (the ICS-PC cable ties the robot's TX to DTR; docs/rcb1.md §1.1), timed reads.
//
// Errors: UNAVAILABLE when the port cannot be opened or configured, DEADLINE_EXCEEDED when a
// read times out (with what did arrive kept in the error message's byte count).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace oldex::robotd {

struct SerialOptions {
  int baud = 115200;
  bool dtr_low = true;
};

class SerialPort {
 public:
  static absl::StatusOr<SerialPort> Open(const std::string& path, const SerialOptions& options);
  SerialPort(SerialPort&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) {
    other.fd_ = -1;
  }
  SerialPort& operator=(SerialPort&&) = delete;
  ~SerialPort();

  absl::Status Write(const std::vector<std::uint8_t>& bytes);
  // Read returns exactly `n` bytes, or DEADLINE_EXCEEDED after `timeout` (bytes read so far are
  // in `partial` if given).
  absl::StatusOr<std::vector<std::uint8_t>> Read(std::size_t n, std::chrono::milliseconds timeout,
                                                 std::vector<std::uint8_t>* partial = nullptr);
  // Discard bytes already received and not read.
  void FlushInput();
  const std::string& path() const { return path_; }

 private:
  SerialPort(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_;
  std::string path_;
};

}  // namespace oldex::robotd
