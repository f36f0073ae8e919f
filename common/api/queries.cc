#include "common/api/queries.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "common/dataset/dataset.h"

namespace oldex::api {
namespace {

absl::string_view Absl(std::string_view s) { return absl::string_view(s.data(), s.size()); }

bool IsJson(std::string_view text, const std::string& name) {
  if (absl::EndsWith(name, ".json") || absl::EndsWith(name, ".jsonl")) return true;
  const absl::string_view body = absl::StripLeadingAsciiWhitespace(Absl(text));
  return !body.empty() && body.front() == '{';
}

absl::StatusOr<std::vector<Query>> JsonQueries(std::string_view text, const std::string& name) {
  Query whole{name, {}, ""};
  if (google::protobuf::util::JsonStringToMessage(std::string(text), &whole.sequence).ok()) {
    whole.expected = whole.sequence.label();
    whole.sequence.clear_label();
    return std::vector<Query>{std::move(whole)};
  }
  std::vector<Query> out;
  int n = 0;
  for (absl::string_view line : absl::StrSplit(Absl(text), '\n')) {
    ++n;
    if (absl::StripAsciiWhitespace(line).empty()) continue;
    Query q{absl::StrCat(name, ":", n), {}, ""};
    const auto st = google::protobuf::util::JsonStringToMessage(std::string(line), &q.sequence);
    if (!st.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(
          q.where, ": not an oldex.v1.JointSequence in JSON: ", std::string(st.message())));
    }
    q.expected = q.sequence.label();
    q.sequence.clear_label();
    out.push_back(std::move(q));
  }
  if (out.empty()) return absl::InvalidArgumentError(name + ": no sequences");
  return out;
}

// A <joint>_<NN> column: joint index and 1-based frame.
struct Cell {
  std::size_t column;
  std::size_t joint;
  int frame;
};

absl::StatusOr<std::vector<Query>> CsvQueries(std::string_view text, const std::string& name) {
  auto table = dataset::ParseCsvTable(text, name);
  if (!table.ok()) return table.status();
  if (table->rows.empty()) return absl::InvalidArgumentError(name + ": a header but no rows");
  std::vector<std::string> joints;
  std::vector<Cell> cells;
  int frames = 0;
  for (std::size_t i = 0; i < table->header.size(); ++i) {
    const std::string& h = table->header[i].text;
    const std::size_t us = h.rfind('_');
    int frame = 0;
    if (us == std::string::npos || us + 3 != h.size() ||
        !absl::SimpleAtoi(h.substr(us + 1), &frame) || frame < 1) {
      continue;
    }
    const std::string joint = h.substr(0, us);
    auto it = std::find(joints.begin(), joints.end(), joint);
    if (it == joints.end()) it = joints.insert(joints.end(), joint);
    cells.push_back({i, static_cast<std::size_t>(it - joints.begin()), frame});
    frames = std::max(frames, frame);
  }
  if (joints.empty()) {
    return absl::InvalidArgumentError(name + ": no <joint>_<NN> columns (e.g. theta2_01)");
  }
  std::optional<std::size_t> label = table->Column("behavior");
  if (!label) label = table->Column("label");
  std::vector<Query> out;
  for (std::size_t r = 0; r < table->rows.size(); ++r) {
    Query q{absl::StrCat(name, ":", table->lines[r]), {}, ""};
    for (const std::string& j : joints) q.sequence.add_joint_names(j);
    std::vector<std::vector<bool>> present(static_cast<std::size_t>(frames),
                                           std::vector<bool>(joints.size(), false));
    for (int f = 0; f < frames; ++f) {
      v1::Frame* fr = q.sequence.add_frames();
      for (std::size_t j = 0; j < joints.size(); ++j) fr->add_positions_deg(0);
    }
    for (const Cell& c : cells) {
      if (dataset::IsMissingText(table->rows[r][c.column].text)) continue;
      const auto v = dataset::NumberAt(*table, r, c.column);
      if (!v.ok()) return v.status();
      q.sequence.mutable_frames(c.frame - 1)->set_positions_deg(static_cast<int>(c.joint), *v);
      present[static_cast<std::size_t>(c.frame - 1)][c.joint] = true;
    }
    for (int f = 0; f < frames; ++f) {
      for (std::size_t j = 0; j < joints.size(); ++j) {
        if (!present[static_cast<std::size_t>(f)][j]) {
          q.sequence.mutable_frames(f)->add_missing_joints(static_cast<std::uint32_t>(j));
        }
      }
    }
    if (label) q.expected = table->rows[r][*label].text;
    out.push_back(std::move(q));
  }
  return out;
}

}  // namespace

absl::StatusOr<std::vector<Query>> ParseQueries(std::string_view text, const std::string& name) {
  return IsJson(text, name) ? JsonQueries(text, name) : CsvQueries(text, name);
}

}  // namespace oldex::api
