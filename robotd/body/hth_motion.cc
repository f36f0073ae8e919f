#include "robotd/body/hth_motion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace oldex::robotd {

absl::StatusOr<std::vector<HthPose>> ParseHthCsv(absl::string_view text, absl::string_view name) {
  std::vector<HthPose> poses;
  int line_no = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_no;
    line = absl::StripTrailingAsciiWhitespace(line);
    if (line_no == 1 || line.empty()) continue;  // the header
    auto error = [&](const std::string& what) {
      return absl::InvalidArgumentError(absl::StrCat(std::string(name), ":", line_no, ": ", what));
    };
    const std::vector<absl::string_view> cells = absl::StrSplit(line, ',');
    if (cells.size() < 3 + kHthChannels) {
      return error(absl::StrCat(cells.size(), " columns; a pose has 2 ignored, the speed and ",
                                kHthChannels, " channels"));
    }
    HthPose p;
    if (!absl::SimpleAtoi(absl::StripAsciiWhitespace(cells[2]), &p.speed) || p.speed < 0 ||
        p.speed > rcb1::kMaxSpeed) {
      return error(absl::StrCat("speed '", std::string(cells[2]), "' is not 0..7"));
    }
    for (int c = 0; c < kHthChannels; ++c) {
      int v = 0;
      if (!absl::SimpleAtoi(absl::StripAsciiWhitespace(cells[3 + c]), &v)) {
        return error(
            absl::StrCat("channel ", c + 1, ": '", std::string(cells[3 + c]), "' is not a number"));
      }
      if (v != kHthUnused) p.relative[static_cast<std::size_t>(c)] = v;
    }
    poses.push_back(p);
  }
  if (poses.empty())
    return absl::InvalidArgumentError(absl::StrCat(std::string(name), ": no poses"));
  return poses;
}

absl::StatusOr<std::vector<HthPose>> ReadHthCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseHthCsv(ss.str(), path);
}

rcb1::Positions HthPositions(const HthPose& pose, int board, const KhrHome& home) {
  rcb1::Positions p = home[static_cast<std::size_t>(board)];
  for (int c = 0; c < rcb1::kChannels; ++c) {
    const auto& rel = pose.relative[static_cast<std::size_t>(board * rcb1::kChannels + c)];
    if (!rel) continue;
    p[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(std::clamp(p[c] + *rel, 0, 180));
  }
  return p;
}

absl::Status PlayHth(rcb1::Rcb1Driver& driver, const std::vector<HthPose>& poses,
                     const KhrHome& home, double time_scale) {
  std::array<rcb1::Positions, 2> last = home;
  for (const HthPose& pose : poses) {
    double largest = 0;
    for (int board : {0, 1}) {
      const rcb1::Positions p = HthPositions(pose, board, home);
      for (int c = 0; c < rcb1::kChannels; ++c) {
        largest = std::max(largest, std::abs(double(p[c]) - last[board][c]));
      }
      if (auto s = driver.SetPositions(board, pose.speed, p); !s.ok()) return s;
      last[static_cast<std::size_t>(board)] = p;
    }
    const double wait = std::max(largest, 10.0) * rcb1::SecondsPerDegree(pose.speed) / time_scale;
    std::this_thread::sleep_for(std::chrono::duration<double>(wait));
  }
  return absl::OkStatus();
}

absl::Status StorableHth(const std::vector<HthPose>& poses) {
  if (poses.size() > static_cast<std::size_t>(rcb1::kMotionPositions)) {
    return absl::InvalidArgumentError(
        absl::StrCat(poses.size(), " poses; a stored motion holds ", rcb1::kMotionPositions));
  }
  return absl::OkStatus();
}

absl::Status StoreHth(rcb1::Rcb1Driver& driver, const std::vector<HthPose>& poses,
                      const KhrHome& home, int motion) {
  if (auto s = StorableHth(poses); !s.ok()) return s;
  for (int board : {0, 1}) {
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (auto s = driver.WriteMotionPosition(board, motion, static_cast<int>(i), poses[i].speed,
                                              HthPositions(poses[i], board, home));
          !s.ok()) {
        return s;
      }
    }
    if (auto s = driver.SetMotionCount(board, motion, static_cast<int>(poses.size())); !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

}  // namespace oldex::robotd
