#include "robotd/body/joint_map.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <set>

#include "absl/strings/str_cat.h"

namespace oldex::robotd {

double JointChannel::ToServo(double joint_deg) const {
  return std::clamp(offset + sign * joint_deg, min_deg, max_deg);
}

double JointChannel::FromServo(double servo_deg) const { return (servo_deg - offset) / sign; }

JointMap JointMap::Defaults() {
  JointMap m;
  m.joints_ = {{.joint = "theta2", .board = 0, .channel = 7},
               {.joint = "theta3", .board = 0, .channel = 9}};
  return m;
}

absl::StatusOr<JointMap> JointMap::FromYaml(const YAML::Node& joints) {
  if (!joints || !joints.IsMap() || joints.size() == 0) {
    return absl::InvalidArgumentError("joints: a mapping of joint name to {board, channel, ...}");
  }
  JointMap m;
  std::set<std::pair<int, int>> used;
  for (const auto& kv : joints) {
    JointChannel j;
    j.joint = kv.first.as<std::string>();
    const YAML::Node& n = kv.second;
    auto where = [&](const char* field) { return absl::StrCat("joints.", j.joint, ".", field); };
    try {
      if (!n.IsMap())
        return absl::InvalidArgumentError(absl::StrCat("joints.", j.joint, ": a mapping"));
      for (const auto& f : n) {
        const std::string key = f.first.as<std::string>();
        if (key != "board" && key != "channel" && key != "sign" && key != "offset" &&
            key != "min" && key != "max") {
          return absl::InvalidArgumentError(
              absl::StrCat(where(key.c_str()),
                           ": unknown field (board, channel, sign, offset, "
                           "min, max)"));
        }
      }
      if (!n["board"] || !n["channel"]) {
        return absl::InvalidArgumentError(
            absl::StrCat("joints.", j.joint, ": board and channel are required"));
      }
      j.board = n["board"].as<int>();
      j.channel = n["channel"].as<int>();
      if (n["sign"]) j.sign = n["sign"].as<double>();
      if (n["offset"]) j.offset = n["offset"].as<double>();
      if (n["min"]) j.min_deg = n["min"].as<double>();
      if (n["max"]) j.max_deg = n["max"].as<double>();
    } catch (const YAML::Exception& e) {
      return absl::InvalidArgumentError(absl::StrCat("joints.", j.joint, ": ", e.what()));
    }
    if (j.board < 0 || j.board > 31) {
      return absl::InvalidArgumentError(absl::StrCat(where("board"), " is ", j.board, "; 0..31"));
    }
    if (j.channel < 1 || j.channel > 12) {
      return absl::InvalidArgumentError(
          absl::StrCat(where("channel"), " is ", j.channel, "; 1..12"));
    }
    if (j.sign != 1 && j.sign != -1) {
      return absl::InvalidArgumentError(absl::StrCat(where("sign"), " is ", j.sign, "; 1 or -1"));
    }
    if (!(0 <= j.min_deg && j.min_deg <= j.max_deg && j.max_deg <= 180)) {
      return absl::InvalidArgumentError(absl::StrCat("joints.", j.joint, ": limits ", j.min_deg,
                                                     "..", j.max_deg,
                                                     " are not within 0..180 with min <= max"));
    }
    if (!used.insert({j.board, j.channel}).second) {
      return absl::InvalidArgumentError(absl::StrCat("joints.", j.joint, ": board ", j.board,
                                                     " channel ", j.channel,
                                                     " is already another joint's"));
    }
    m.joints_.push_back(std::move(j));
  }
  return m;
}

absl::StatusOr<JointMap> JointMap::Load(const std::string& path) {
  try {
    const YAML::Node root = YAML::LoadFile(path);
    auto m = FromYaml(root["joints"]);
    if (!m.ok()) return absl::InvalidArgumentError(absl::StrCat(path, ": ", m.status().message()));
    return m;
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what()));
  }
}

const JointChannel* JointMap::Find(const std::string& joint) const {
  for (const JointChannel& j : joints_) {
    if (j.joint == joint) return &j;
  }
  return nullptr;
}

std::vector<int> JointMap::boards() const {
  std::set<int> b;
  for (const JointChannel& j : joints_) b.insert(j.board);
  return {b.begin(), b.end()};
}

}  // namespace oldex::robotd
