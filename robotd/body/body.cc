#include "robotd/body/body.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace oldex::robotd {

const char* LifecycleName(LifecycleState s) {
  switch (s) {
    case LifecycleState::kUnconfigured:
      return "unconfigured";
    case LifecycleState::kInactive:
      return "inactive";
    case LifecycleState::kActive:
      return "active";
  }
  return "?";
}

absl::Status Body::Expect(LifecycleState s, const char* transition) const {
  if (state_ == s) return absl::OkStatus();
  return absl::FailedPreconditionError(absl::StrCat(
      transition, " needs a body that is ", LifecycleName(s), "; it is ", LifecycleName(state_)));
}

absl::Status Body::Configure() {
  std::lock_guard lock(mu_);
  if (auto s = Expect(LifecycleState::kUnconfigured, "configure"); !s.ok()) return s;
  std::string line = options_.serial;
  std::unique_ptr<rcb1::PtyRcb1> emulator;
  if (line.empty()) {
    const double scale = options_.time_scale;
    emulator = std::make_unique<rcb1::PtyRcb1>(
        options_.joints.boards(),
        [scale] {
          return scale *
                 std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
                     .count();
        },
        options_.servo_error);
    if (!emulator->ok()) return absl::UnavailableError("cannot open a pseudo-terminal");
    line = emulator->path();
    spdlog::info("virtual body: RCB-1 boards {} emulated on {}",
                 absl::StrJoin(options_.joints.boards(), ","), line);
  }
  if (auto s = OpenLine(line); !s.ok()) return s;
  emulator_ = std::move(emulator);
  line_ = line;
  line_down_ = absl::OkStatus();
  state_ = LifecycleState::kInactive;
  spdlog::info("body configured on {}", line_);
  return absl::OkStatus();
}

absl::Status Body::OpenLine(const std::string& line) {
  auto port = SerialPort::Open(line, {.dtr_low = options_.dtr_low});
  if (!port.ok()) return port.status();
  auto driver = std::make_unique<rcb1::Rcb1Driver>(*std::move(port));
  for (int board : options_.joints.boards()) {
    if (auto p = driver->GetPositions(board); !p.ok()) {
      return absl::UnavailableError(absl::StrCat("RCB-1 board ", board, " on ", line,
                                                 " does not answer: ", p.status().message()));
    }
  }
  performer_.reset();
  driver_ = std::move(driver);
  performer_ = std::make_unique<Performer>(*driver_, options_.joints);
  return absl::OkStatus();
}

void Body::LineDown(const absl::Status& why) {
  performer_.reset();
  driver_.reset();  // closes the port
  line_down_ = absl::UnavailableError(
      absl::StrCat("serial line ", line_, " is down (", why.message(), "); reconnecting"));
  spdlog::error("{}", std::string(line_down_.message()));
}

absl::Status Body::CheckLine() {
  std::lock_guard lock(mu_);
  if (state_ == LifecycleState::kUnconfigured) return absl::OkStatus();
  if (line_down_.ok()) {
    for (int board : options_.joints.boards()) {
      if (auto p = driver_->GetPositions(board); !p.ok()) {
        LineDown(p.status());
        return line_down_;
      }
    }
    return absl::OkStatus();
  }
  if (auto s = OpenLine(line_); !s.ok()) {
    spdlog::debug("serial line {} still down: {}", line_, s.ToString());
    return line_down_;
  }
  line_down_ = absl::OkStatus();
  spdlog::info("serial line {} is back; every board answers", line_);
  return absl::OkStatus();
}

absl::Status Body::Activate() {
  std::lock_guard lock(mu_);
  if (auto s = Expect(LifecycleState::kInactive, "activate"); !s.ok()) return s;
  state_ = LifecycleState::kActive;
  return absl::OkStatus();
}

absl::Status Body::Deactivate() {
  std::lock_guard lock(mu_);
  if (auto s = Expect(LifecycleState::kActive, "deactivate"); !s.ok()) return s;
  state_ = LifecycleState::kInactive;
  return absl::OkStatus();
}

absl::Status Body::Cleanup() {
  std::lock_guard lock(mu_);
  if (auto s = Expect(LifecycleState::kInactive, "cleanup"); !s.ok()) return s;
  performer_.reset();
  driver_.reset();
  emulator_.reset();
  line_.clear();
  state_ = LifecycleState::kUnconfigured;
  return absl::OkStatus();
}

LifecycleState Body::state() const {
  std::lock_guard lock(mu_);
  return state_;
}

std::string Body::line() const {
  std::lock_guard lock(mu_);
  return line_;
}

absl::StatusOr<behavior::JointSequence> Body::Perform(const behavior::JointSequence& plan,
                                                      double frames_per_second,
                                                      const std::set<std::string>& lost) {
  std::lock_guard lock(mu_);
  if (auto s = Expect(LifecycleState::kActive, "perform"); !s.ok()) return s;
  if (!line_down_.ok()) return line_down_;
  const double scale = options_.serial.empty() ? options_.time_scale : 1;
  auto body = performer_->Perform(
      plan, {.frames_per_second = frames_per_second, .time_scale = scale}, lost);
  if (!body.ok() && absl::IsUnavailable(body.status())) LineDown(body.status());
  return body;
}

}  // namespace oldex::robotd
