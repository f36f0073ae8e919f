#include "robotd/motion/sequencer.h"

#include <cmath>

#include <spdlog/spdlog.h>

#include <utility>

#include "absl/strings/str_cat.h"
#include "common/kinematics/arm.h"

namespace oldex::robotd {

void Sequencer::Add(double t, const cv::Mat& frame) { AddCentres(t, detector_.Detect(frame)); }

void Sequencer::AddCentres(double t, const std::vector<std::optional<cv::Point2d>>& found) {
  ++seen_;
  auto at = [&](int i) -> std::optional<Eigen::Vector2d> {
    const auto& c = found[static_cast<std::size_t>(i)];
    if (!c) return std::nullopt;
    return Eigen::Vector2d(c->x, c->y);
  };
  const auto shoulder = at(arm_.shoulder), elbow = at(arm_.elbow), hand = at(arm_.hand);
  Sample now{t, std::nullopt, std::nullopt};
  if (shoulder && elbow) now.theta2 = kinematics::ShoulderFromLandmarks(*shoulder, *elbow);
  if (shoulder && elbow && hand) {
    if (auto a = kinematics::ArmFromLandmarks(*shoulder, *elbow, *hand)) now.theta3 = a->theta3_deg;
  }
  // Centres so far apart that their differences overflow give no angle: missing, and repaired
  // and counted as such, not a NaN passed on.
  if (now.theta2 && !std::isfinite(*now.theta2)) now.theta2.reset();
  if (now.theta3 && !std::isfinite(*now.theta3)) now.theta3.reset();
  const std::vector<std::optional<cv::Point2d>> marks = {
      found[static_cast<std::size_t>(arm_.shoulder)], found[static_cast<std::size_t>(arm_.elbow)],
      found[static_cast<std::size_t>(arm_.hand)]};
  if (!last_.empty()) {
    bool moved = false;
    for (std::size_t i = 0; i < marks.size() && !moved; ++i) {
      moved = marks[i].has_value() != last_[i].has_value() ||
              (marks[i] && cv::norm(*marks[i] - *last_[i]) >= options_.min_motion_px);
    }
    if (!moved) {
      held_ = now;  // insignificant motion: not recorded, unless it ends a hold
      return;
    }
  }
  // Motion again after a hold: the hold's last frame is recorded too, so that interpolation
  // between recorded frames keeps the hold.
  if (held_) Record(*std::exchange(held_, std::nullopt));
  Record(now);
  last_ = marks;
}

void Sequencer::Record(const Sample& s) {
  for (Track* track : {&theta2_, &theta3_}) track->t.push_back(s.t);
  theta2_.angle.push_back(s.theta2);
  theta3_.angle.push_back(s.theta3);
}

absl::StatusOr<SequenceResult> Sequencer::Finish(double start, double stop, int frames) const {
  if (frames < 2 || !(stop > start)) {
    return absl::InvalidArgumentError(
        absl::StrCat("a sequence needs frames >= 2 and stop > start (got ", frames, ", ", start,
                     "..", stop, ")"));
  }
  if (theta2_.t.empty()) return absl::FailedPreconditionError("no frames were observed");
  SequenceResult r;
  r.frames_seen = seen_;
  r.frames_recorded = static_cast<int>(theta2_.t.size());
  for (auto [name, source] : {std::pair{"theta2", &theta2_}, std::pair{"theta3", &theta3_}}) {
    Track track = *source;
    if (held_) {  // a hold at the end
      track.t.push_back(held_->t);
      track.angle.push_back(source == &theta2_ ? held_->theta2 : held_->theta3);
    }
    const RepairStats stats = Repair(track, options_.repair);
    std::vector<double> values = Resample(track, start, stop, frames);
    if (values.empty()) continue;  // never seen
    if (stats.indeterminable + stats.too_fast + stats.unrepairable > 0) {
      spdlog::info("{}: {} missing and {} too-fast samples repaired, {} unrepairable, of {}", name,
                   stats.indeterminable, stats.too_fast, stats.unrepairable, r.frames_recorded);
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
