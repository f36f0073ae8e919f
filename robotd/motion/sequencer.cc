#include "robotd/motion/sequencer.h"

#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "common/kinematics/arm.h"

namespace oldex::robotd {

void Sequencer::Add(double t, const cv::Mat& frame) { AddCentres(t, detector_.Detect(frame)); }

void Sequencer::AddCentres(double t, const std::vector<std::optional<cv::Point2d>>& found) {
  auto at = [&](int i) -> std::optional<Eigen::Vector2d> {
    const auto& c = found[static_cast<std::size_t>(i)];
    if (!c) return std::nullopt;
    return Eigen::Vector2d(c->x, c->y);
  };
  const auto shoulder = at(arm_.shoulder), elbow = at(arm_.elbow), hand = at(arm_.hand);
  std::optional<double> t2, t3;
  if (shoulder && elbow) t2 = kinematics::ShoulderFromLandmarks(*shoulder, *elbow);
  if (shoulder && elbow && hand) {
    if (auto arm = kinematics::ArmFromLandmarks(*shoulder, *elbow, *hand)) t3 = arm->theta3_deg;
  }
  for (Track* track : {&theta2_, &theta3_}) track->t.push_back(t);
  theta2_.angle.push_back(t2);
  theta3_.angle.push_back(t3);
}

absl::StatusOr<SequenceResult> Sequencer::Finish(double start, double stop, int frames) const {
  if (frames < 2 || !(stop > start)) {
    return absl::InvalidArgumentError(
        absl::StrCat("a sequence needs frames >= 2 and stop > start (got ", frames, ", ", start,
                     "..", stop, ")"));
  }
  if (theta2_.t.empty()) return absl::FailedPreconditionError("no frames were observed");
  SequenceResult r;
  r.frames_seen = static_cast<int>(theta2_.t.size());
  for (auto [name, source] : {std::pair{"theta2", &theta2_}, std::pair{"theta3", &theta3_}}) {
    Track track = *source;
    const RepairStats stats = Repair(track, repair_);
    std::vector<double> values = Resample(track, start, stop, frames);
    if (values.empty()) continue;  // never seen
    if (stats.indeterminable + stats.too_fast + stats.unrepairable > 0) {
      spdlog::info("{}: {} missing and {} too-fast samples repaired, {} unrepairable, of {}", name,
                   stats.indeterminable, stats.too_fast, stats.unrepairable, r.frames_seen);
    }
    r.repairs[name] = stats;
    r.segments[name] = Segments(values);
    r.sequence.joints.push_back(name);
    r.sequence.angles.push_back(std::move(values));
  }
  if (r.sequence.joints.empty()) {
    return absl::FailedPreconditionError(
        absl::StrCat("no joint was seen in any of the ", r.frames_seen, " frames"));
  }
  return r;
}

}  // namespace oldex::robotd
