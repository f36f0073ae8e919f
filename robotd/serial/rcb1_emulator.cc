#include "robotd/serial/rcb1_emulator.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace oldex::robotd::rcb1 {
namespace {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

double Rcb1Emulator::Servo::At(double t) const {
  const double span = std::abs(to - from) * seconds_per_degree;
  if (span <= 0 || t >= start + span) return to;
  return from + (to - from) * (t - start) / span;
}

Rcb1Emulator::Rcb1Emulator(std::vector<int> boards, Clock clock, ServoError error)
    : clock_(clock ? std::move(clock) : Clock(SteadySeconds)), error_(std::move(error)) {
  for (int b : boards) {
    Board& board = boards_[b];
    board.home.fill(90);
  }
}

std::optional<Packet> Rcb1Emulator::Feed(std::uint8_t byte) {
  if (pending_.empty() && !Info(byte)) return std::nullopt;  // not a command: resync
  // A command byte in the middle of a packet starts over (the host gave up on the last one),
  // except Set-ID's second byte 0x5A, which is data-range anyway.
  if (!pending_.empty() && byte >= 0xE8 && Info(byte)) pending_.clear();
  pending_.push_back(byte);
  const int need = Info(pending_.front())->request_bytes;
  if (static_cast<int>(pending_.size()) < need) return std::nullopt;
  Packet request = std::move(pending_);
  pending_.clear();
  if (Checksum(std::span(request).first(request.size() - 1)) != request.back()) return Packet{};
  return Handle(request);
}

void Rcb1Emulator::MoveTo(int board, int speed, const std::uint8_t* positions) {
  Board& b = boards_.at(board);
  const double now = clock_();
  for (int c = 0; c < kChannels; ++c) {
    Servo& s = b.servos[static_cast<std::size_t>(c)];
    if (positions[c] > 180) continue;  // special values (free, 255 "not driven") hold
    s.from = s.At(now);
    s.to = positions[c];
    if (error_) s.to = std::clamp(s.to + error_(board, c, s.to), 0.0, 180.0);
    s.start = now;
    s.seconds_per_degree = SecondsPerDegree(speed);
  }
}

Packet Rcb1Emulator::Handle(const Packet& r) {
  const std::uint8_t cmd = r[0];
  if (cmd == kGetId) {
    const std::uint8_t id = static_cast<std::uint8_t>(boards_.begin()->first);
    return {id, Checksum(std::span(&id, 1))};
  }
  const int id = cmd == kSetId ? r[2] : r[1];
  auto it = boards_.find(id);
  if (cmd == kSetId) return {static_cast<std::uint8_t>(id), kAck};  // ids are fixed here
  if (it == boards_.end()) return {};                               // not on this line
  Board& b = it->second;
  const auto ack = Packet{static_cast<std::uint8_t>(id), kAck};
  auto with_checksum = [](Packet p) {
    p.push_back(Checksum(p));
    return p;
  };
  switch (cmd) {
    case kSetPositions:
      MoveTo(id, r[2], &r[3]);
      return ack;
    case kGetPositions: {
      Packet p{static_cast<std::uint8_t>(id)};
      for (std::uint8_t v : Current(id)) p.push_back(v);
      return with_checksum(p);
    }
    case kSetHome:
      b.home = Current(id);
      return ack;
    case kGetHome: {
      Packet p{static_cast<std::uint8_t>(id)};
      p.insert(p.end(), b.home.begin(), b.home.end());
      return with_checksum(p);
    }
    case kWriteMotionPosition: {
      if (r[2] >= kMotions || r[3] >= kMotionPositions) return {};
      auto& slot = b.motions[r[2]][r[3]];
      std::copy(r.begin() + 4, r.begin() + 4 + 1 + kChannels, slot.begin());
      return ack;
    }
    case kReadMotionPosition: {
      if (r[2] >= kMotions || r[3] >= kMotionPositions) return {};
      Packet p{static_cast<std::uint8_t>(id)};
      const auto& slot = b.motions[r[2]][r[3]];
      p.insert(p.end(), slot.begin(), slot.end());
      return with_checksum(p);
    }
    case kSetMotionCount:
      if (r[2] >= kMotions || r[3] > kMotionPositions) return {};
      b.counts[r[2]] = r[3];
      return ack;
    case kGetMotionCount:
      if (r[2] >= kMotions) return {};
      return with_checksum(
          {static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(b.counts[r[2]])});
    case kPlayMotion: {
      if (r[2] >= kMotions) return {};
      // The emulator goes straight to the motion's last position at its speed.
      const int n = b.counts[r[2]];
      if (n > 0) {
        const auto& last = b.motions[r[2]][static_cast<std::size_t>(n - 1)];
        MoveTo(id, last[0], &last[1]);
      }
      return ack;
    }
    default:
      return {};
  }
}

Positions Rcb1Emulator::Current(int board) const {
  Positions p{};
  auto it = boards_.find(board);
  if (it == boards_.end()) return p;
  const double now = clock_();
  for (int c = 0; c < kChannels; ++c) {
    p[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(
        std::lround(it->second.servos[static_cast<std::size_t>(c)].At(now)));
  }
  return p;
}

int Rcb1Emulator::motion_count(int board, int motion) const {
  auto it = boards_.find(board);
  return it == boards_.end() ? 0 : it->second.counts[static_cast<std::size_t>(motion)];
}

PtyRcb1::PtyRcb1(std::vector<int> boards, Rcb1Emulator::Clock clock, Rcb1Emulator::ServoError error)
    : emulator_(std::move(boards), std::move(clock), std::move(error)) {
  master_ = posix_openpt(O_RDWR | O_NOCTTY);
  if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
    if (master_ >= 0) close(master_);
    master_ = -1;
    return;
  }
  path_ = ptsname(master_);
  // Raw bytes both ways: no echo, no line discipline.
  termios t{};
  tcgetattr(master_, &t);
  cfmakeraw(&t);
  tcsetattr(master_, TCSANOW, &t);
  thread_ = std::thread([this] { Run(); });
}

PtyRcb1::~PtyRcb1() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (master_ >= 0) close(master_);
}

void PtyRcb1::Run() {
  std::uint8_t buf[256];
  while (!stop_) {
    pollfd p{master_, POLLIN, 0};
    if (poll(&p, 1, 20) <= 0) continue;
    // Once the last client has closed the line, the master reports a hang-up (and reads fail
    // with EIO) at once, every time, until a client opens it again: wait a little instead of
    // spinning.  5 ms is well within a command's reply time (10-30 ms).
    const ssize_t n = (p.revents & POLLIN) ? read(master_, buf, sizeof buf) : -1;
    if (n <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    for (ssize_t i = 0; i < n; ++i) {
      std::optional<Packet> reply;
      {
        std::lock_guard lock(mu_);
        reply = emulator_.Feed(buf[i]);
      }
      if (!reply) continue;
      ++requests_;
      if (reply->empty()) continue;
      if (drop_ > 0) {
        --drop_;
        continue;
      }
      if (corrupt_ > 0 && reply->size() > 2) {
        --corrupt_;
        reply->back() ^= 0x01;
      } else if (corrupt_ > 0) {
        --corrupt_;
        (*reply)[1] ^= 0x01;  // an ACK that is not one
      }
      if (write(master_, reply->data(), reply->size()) < 0) continue;
    }
  }
}

Positions PtyRcb1::Current(int board) {
  std::lock_guard lock(mu_);
  return emulator_.Current(board);
}

int PtyRcb1::motion_count(int board, int motion) {
  std::lock_guard lock(mu_);
  return emulator_.motion_count(board, motion);
}

}  // namespace oldex::robotd::rcb1
