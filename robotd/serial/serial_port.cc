#include "robotd/serial/serial_port.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cstring>

#include "absl/strings/str_cat.h"

namespace oldex::robotd {
namespace {

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    default:
      return 0;
  }
}

}  // namespace

absl::StatusOr<SerialPort> SerialPort::Open(const std::string& path, const SerialOptions& o) {
  const speed_t speed = BaudConstant(o.baud);
  if (speed == 0) return absl::InvalidArgumentError(absl::StrCat("unsupported baud rate ", o.baud));
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    return absl::UnavailableError(absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  SerialPort port(fd, path);
  termios t{};
  if (tcgetattr(fd, &t) != 0) {
    return absl::UnavailableError(
        absl::StrCat(path, " is not a serial line: ", std::strerror(errno)));
  }
  cfmakeraw(&t);  // 8 data bits, no parity, no echo or line editing
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  t.c_cflag |= CLOCAL | CREAD;
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot configure ", path, ": ", std::strerror(errno)));
  }
  if (o.dtr_low) {
    int dtr = TIOCM_DTR;
    // A pseudo-terminal has no modem lines (EINVAL/ENOTTY): nothing to hold low there.
    if (ioctl(fd, TIOCMBIC, &dtr) != 0 && errno != EINVAL && errno != ENOTTY) {
      return absl::UnavailableError(
          absl::StrCat("cannot lower DTR on ", path, ": ", std::strerror(errno)));
    }
  }
  return port;
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

absl::Status SerialPort::Write(const std::vector<std::uint8_t>& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      return absl::UnavailableError(absl::StrCat("write to ", path_, ": ", std::strerror(errno)));
    done += static_cast<std::size_t>(n);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::uint8_t>> SerialPort::Read(std::size_t n,
                                                           std::chrono::milliseconds timeout,
                                                           std::vector<std::uint8_t>* partial) {
  std::vector<std::uint8_t> out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (out.size() < n) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    pollfd p{fd_, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>(left.count()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    std::uint8_t buf[64];
    const ssize_t got = ::read(fd_, buf, std::min(sizeof buf, n - out.size()));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      return absl::UnavailableError(
          absl::StrCat("read from ", path_, ": ", got < 0 ? std::strerror(errno) : "closed"));
    }
    out.insert(out.end(), buf, buf + got);
  }
  if (out.size() < n) {
    if (partial) *partial = out;
    return absl::DeadlineExceededError(absl::StrCat("read from ", path_, ": ", out.size(), " of ",
                                                    n, " bytes within ", timeout.count(), " ms"));
  }
  return out;
}

void SerialPort::FlushInput() { tcflush(fd_, TCIFLUSH); }

}  // namespace oldex::robotd
