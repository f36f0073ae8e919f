#include "common/experiments/simulator.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "common/context/sequence_example.h"

namespace oldex::experiments {

using behavior::BehaviorTemplate;
using behavior::JointSequence;
using behavior::kDefaultFrames;
using behavior::PaperBehaviors;
using behavior::TableOneDelta;

std::vector<SimulatedSequence> Simulate(const SimulatorOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::vector<const BehaviorTemplate*> behaviors;
  for (const BehaviorTemplate& b : PaperBehaviors()) {
    if (o.behaviors.empty() ||
        std::find(o.behaviors.begin(), o.behaviors.end(), b.name) != o.behaviors.end()) {
      behaviors.push_back(&b);
    }
  }
  const char* joints[] = {"theta2", "theta3"};
  // Double-sided error: one sign per behaviour, joint and frame.
  std::map<std::pair<const BehaviorTemplate*, int>, std::vector<double>> sign;
  for (const BehaviorTemplate* b : behaviors) {
    for (int j = 0; j < 2; ++j) {
      std::vector<double>& s = sign[{b, j}];
      for (int f = 0; f < kDefaultFrames; ++f) {
        s.push_back(o.double_sided ? (rng() % 2 ? 1.0 : -1.0) : 1.0);
      }
    }
  }
  auto broken = [&](const std::string& robot, int r) {
    if (o.break_at < 0 || r < o.break_at) return false;
    return o.broken == Broken::kBoth || (o.broken == Broken::kOne && robot == "A");
  };
  // The last elbow angles each robot observed, per behaviour (for the extra-joint rule).
  std::map<std::pair<std::string, const BehaviorTemplate*>, double> last_elbow;
  std::vector<SimulatedSequence> out;
  std::uint64_t next_id[2] = {1, 1};
  for (int r = 0; r < o.repetitions; ++r) {
    const std::string robot = r % 2 == 0 ? "A" : "B";
    const std::string teacher = r % 2 == 0 ? "B" : "A";
    for (const BehaviorTemplate* b : behaviors) {
      const std::vector<double>* tmpl[] = {&b->theta2, &b->theta3};
      for (int k = 0; k < o.instances_per_behavior; ++k) {
        SimulatedSequence s;
        s.simulated = r > o.measured;
        JointSequence& q = s.sequence;
        q.robot_id = robot;
        q.sequence_id = next_id[r % 2]++;
        q.iteration = r;
        q.label = b->name;
        for (int j = 0; j < 2; ++j) {
          if (j == 1 && broken(robot, r)) continue;  // the lost elbow delivers nothing
          q.joints.push_back(joints[j]);
          std::vector<double> row(kDefaultFrames);
          const bool hold = j == 1 && r > 0 && broken(teacher, r - 1) && !broken(robot, r);
          for (int f = 0; f < kDefaultFrames; ++f) {
            const double base = (*tmpl[j])[static_cast<std::size_t>(f)];
            const double delta = TableOneDelta(joints[j], base);
            if (hold) {
              // The teacher showed no elbow: perform it at the last angle observed.
              row[static_cast<std::size_t>(f)] = last_elbow[{robot, b}] + unit(rng) * delta;
            } else {
              row[static_cast<std::size_t>(f)] =
                  base + sign[{b, j}][static_cast<std::size_t>(f)] * r * o.drift_scale * delta +
                  unit(rng) * delta;
            }
          }
          if (j == 1 && !hold) last_elbow[{teacher, b}] = row.back();
          q.angles.push_back(std::move(row));
        }
        out.push_back(std::move(s));
      }
    }
  }
  return out;
}

std::vector<context::ContextEvent> DelimitRepetitions(const std::vector<SimulatedSequence>& data,
                                                      context::Delimiter& oldex) {
  std::vector<context::ContextEvent> events;
  auto end = [&] {
    for (context::ContextEvent& e : oldex.EndIteration()) events.push_back(std::move(e));
  };
  int at = data.empty() ? 0 : data.front().sequence.iteration;
  for (const SimulatedSequence& s : data) {
    if (s.sequence.iteration != at) {
      end();
      at = s.sequence.iteration;
    }
    // Simulate() produces valid sequences, which Observe() always accepts.
    (void)oldex.Observe(context::ToExample(s.sequence));
  }
  if (!data.empty()) end();
  return events;
}

}  // namespace oldex::experiments
