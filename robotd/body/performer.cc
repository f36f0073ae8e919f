#include "robotd/body/performer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "absl/strings/str_cat.h"

namespace oldex::robotd {
namespace {

constexpr double kStepShare = 0.75;  // of the frame period, for the servos' move

}  // namespace

absl::StatusOr<behavior::JointSequence> Performer::Perform(const behavior::JointSequence& plan,
                                                           const PerformOptions& options,
                                                           const std::set<std::string>& lost) {
  if (!(options.frames_per_second > 0 && options.frames_per_second <= 1000) ||
      !(options.time_scale > 0)) {
    return absl::InvalidArgumentError("frames_per_second must be in (0, 1000], time_scale > 0");
  }
  const std::size_t frames = plan.angles.empty() ? 0 : plan.angles.front().size();
  if (frames == 0) return absl::InvalidArgumentError("the motion plan has no frames");

  // The joints performed: in the plan, in the map, not lost.
  std::vector<std::pair<std::size_t, const JointChannel*>> joints;
  for (std::size_t j = 0; j < plan.joints.size(); ++j) {
    const JointChannel* c = map_.Find(plan.joints[j]);
    if (!c) {
      spdlog::debug("motion joint {} is not in the joint map; not performed", plan.joints[j]);
      continue;
    }
    if (!lost.count(c->joint)) joints.emplace_back(j, c);
  }
  std::map<int, rcb1::Positions> pose;  // board -> positions being commanded
  for (int board : map_.boards()) {
    auto p = driver_.GetPositions(board);
    if (!p.ok()) return p.status();
    pose[board] = *p;
  }
  behavior::JointSequence body;
  body.robot_id = plan.robot_id;
  body.label = plan.label;
  for (const auto& [j, c] : joints) body.joints.push_back(c->joint);
  body.angles.assign(joints.size(), std::vector<double>(frames));

  // Command sets frame f's positions, at the slowest speed that makes the largest step within
  // `seconds`; it returns that step.
  auto command = [&](std::size_t f, double seconds) -> absl::StatusOr<double> {
    std::map<int, double> largest_step;
    for (const auto& [j, c] : joints) {
      const double target = plan.angles[j][f];
      if (std::isnan(target)) continue;
      auto& slot = pose[c->board][static_cast<std::size_t>(c->channel - 1)];
      const double servo = c->ToServo(target);
      largest_step[c->board] = std::max(largest_step[c->board], std::abs(servo - slot));
      slot = static_cast<std::uint8_t>(std::lround(servo));
    }
    double largest = 0;
    for (const auto& [board, step] : largest_step) {
      if (auto s = driver_.SetPositions(board, rcb1::SpeedFor(step, seconds), pose[board]);
          !s.ok()) {
        return s;
      }
      largest = std::max(largest, step);
    }
    return largest;
  };
  auto wall = [&](double seconds) {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(seconds / options.time_scale));
  };
  // Get into the first pose at full speed before the performance starts (a teacher starts a
  // gesture from its first pose; the approach is not part of it).
  auto approach = command(0, 0);
  if (!approach.ok()) return approach.status();
  std::this_thread::sleep_for(wall(*approach * rcb1::SecondsPerDegree(0) + 0.02));

  const double period_s = 1.0 / options.frames_per_second;
  auto next = std::chrono::steady_clock::now();
  for (std::size_t f = 0; f < frames; ++f) {
    if (f > 0) {
      // The step is planned to end a quarter period early: sending the packet, the servos'
      // spread about the speed heuristic and a late wake-up take the rest.
      if (auto s = command(f, kStepShare * period_s); !s.ok()) return s.status();
    }
    next += wall(period_s);
    std::this_thread::sleep_until(next);
    std::map<int, rcb1::Positions> held;
    for (int board : map_.boards()) {
      auto p = driver_.GetPositions(board);
      if (!p.ok()) return p.status();
      held[board] = *p;
    }
    for (std::size_t k = 0; k < joints.size(); ++k) {
      const JointChannel& c = *joints[k].second;
      body.angles[k][f] = c.FromServo(held[c.board][static_cast<std::size_t>(c.channel - 1)]);
    }
  }
  return body;
}

}  // namespace oldex::robotd
