#include "common/api/sequence_proto.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"

namespace oldex::api {
namespace {

absl::Status Invalid(std::string_view where, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(std::string(where), ": ", what));
}

}  // namespace

absl::StatusOr<behavior::JointSequence> FromProto(const v1::JointSequence& s,
                                                  std::string_view where) {
  behavior::JointSequence out;
  out.robot_id = s.robot_id();
  out.sequence_id = s.sequence_id();
  out.iteration = s.iteration();
  out.label = s.label();
  out.joints.assign(s.joint_names().begin(), s.joint_names().end());
  const auto frames = static_cast<std::size_t>(s.frames_size());
  out.angles.assign(out.joints.size(), std::vector<double>(frames));
  for (std::size_t f = 0; f < frames; ++f) {
    const v1::Frame& frame = s.frames(static_cast<int>(f));
    if (frame.positions_deg_size() != s.joint_names_size()) {
      return Invalid(where, absl::StrCat("frames[", f, "] has ", frame.positions_deg_size(),
                                         " positions for ", s.joint_names_size(), " joints"));
    }
    std::vector<bool> missing(out.joints.size(), false);
    for (std::uint32_t m : frame.missing_joints()) {
      if (m >= out.joints.size()) {
        return Invalid(where, absl::StrCat("frames[", f, "].missing_joints has ", m, "; only ",
                                           out.joints.size(), " joints"));
      }
      missing[m] = true;
    }
    for (std::size_t j = 0; j < out.joints.size(); ++j) {
      const double v = frame.positions_deg(static_cast<int>(j));
      if (missing[j]) {
        out.angles[j][f] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      if (!std::isfinite(v)) {
        return Invalid(
            where, absl::StrCat("frames[", f, "].positions_deg[", j, "] (joint '", out.joints[j],
                                "') is ", std::isnan(v) ? "NaN" : "infinite",
                                "; list a missing value in missing_joints"));
      }
      out.angles[j][f] = v;
    }
  }
  return out;
}

v1::JointSequence ToProto(const behavior::JointSequence& s) {
  v1::JointSequence m;
  m.set_robot_id(s.robot_id);
  m.set_sequence_id(s.sequence_id);
  m.set_label(s.label);
  m.set_iteration(s.iteration);
  for (const std::string& j : s.joints) m.add_joint_names(j);
  const std::size_t frames = s.angles.empty() ? 0 : s.angles.front().size();
  for (std::size_t f = 0; f < frames; ++f) {
    v1::Frame* frame = m.add_frames();
    for (std::size_t j = 0; j < s.joints.size(); ++j) {
      const double v = s.angles[j][f];
      frame->add_positions_deg(std::isnan(v) ? 0 : v);
      if (std::isnan(v)) frame->add_missing_joints(static_cast<std::uint32_t>(j));
    }
  }
  return m;
}

}  // namespace oldex::api
