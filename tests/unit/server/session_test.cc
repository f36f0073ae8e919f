// Session without processes or sockets: a real SQLite file in a scratch directory, the paper's
// simulated sequences as Train requests, Classify on the published snapshot.
#include "server/session.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "server/convert.h"
#include "server/store/sqlite_store.h"
#include "tests/testing/paper_requests.h"
#include "tests/testing/scratch_dir.h"

namespace oldex::server {
namespace {

using SessionClassify = testing::ScratchDir;

// A frame lost in the middle of a sequence is interpolated at Classify exactly as in training
// (OLDEX's Compensate along the session's frames): the answer equals the one for the sequence
// with the interpolated value written in.  The case is chosen so that the interpolated value
// passes a test on that very frame, where a missing value would fail it.
TEST_F(SessionClassify, AFrameLostInTheMiddleIsInterpolatedAsInTraining) {
  auto store = SqliteStore::Open((dir_ / "oldex.db").string());
  ASSERT_TRUE(store.ok()) << store.status();
  const Limits limits;
  const auto config = NormalizeConfig({}, limits);
  ASSERT_TRUE(config.ok()) << config.status();
  auto stored = (*store)->CreateSession("s", config->SerializeAsString(), 0);
  ASSERT_TRUE(stored.ok()) << stored.status();
  Session session(*stored, *config, limits);
  const auto requests = testing::PaperIterations("s", {.seed = 1});
  for (std::size_t i = 0; i < 4; ++i) {
    const auto trained = session.Train(requests[i], **store);
    ASSERT_TRUE(trained.ok()) << trained.status();
  }

  bool checked = false;
  for (const v1::JointSequence& original : requests[4].sequences()) {
    v1::JointSequence filled = original;
    filled.clear_label();
    const auto full = session.Classify(filled, std::nullopt);
    ASSERT_TRUE(full.ok()) << full.status();
    for (const v1::PathStep& step : full->path()) {
      if (!step.passed()) continue;
      // "theta2_07 < 12.5": joint theta2, frame 7 (index 6).
      const std::string attribute = step.test().substr(0, step.test().find(' '));
      const std::size_t underscore = attribute.rfind('_');
      const int frame = std::stoi(attribute.substr(underscore + 1)) - 1;
      int joint = -1;
      for (int j = 0; j < filled.joint_names_size(); ++j) {
        if (filled.joint_names(j) == attribute.substr(0, underscore)) joint = j;
      }
      if (joint < 0 || frame < 1 || frame + 1 >= filled.frames_size()) continue;
      const double before = filled.frames(frame - 1).positions_deg(joint);
      const double after = filled.frames(frame + 1).positions_deg(joint);
      filled.mutable_frames(frame)->set_positions_deg(joint, (before + after) / 2);
      v1::JointSequence gap = filled;
      gap.mutable_frames(frame)->set_positions_deg(joint, 0);
      gap.mutable_frames(frame)->add_missing_joints(static_cast<std::uint32_t>(joint));

      const auto want = session.Classify(filled, std::nullopt);
      const auto got = session.Classify(gap, std::nullopt);
      ASSERT_TRUE(want.ok()) << want.status();
      ASSERT_TRUE(got.ok()) << got.status();
      // Only a case where the interpolated value still passes the frame's test tells the two
      // apart from leaving it missing.
      bool passes = false;
      for (const v1::PathStep& s : want->path()) passes |= s.test() == step.test() && s.passed();
      if (!passes) break;
      EXPECT_EQ(got->SerializeAsString(), want->SerializeAsString())
          << "with the gap: " << got->DebugString() << "\ninterpolated: " << want->DebugString();
      checked = true;
      break;
    }
    if (checked) break;
  }
  ASSERT_TRUE(checked) << "no sequence of the paper's data passes a test on an inner frame";
}

}  // namespace
}  // namespace oldex::server
