// Session without processes or sockets: a real SQLite file in a scratch directory, the paper's
// simulated sequences as Train requests, Classify on the published snapshot.
#include "server/sessions/session.h"

#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/sessions/convert.h"
#include "tests/testing/paper_requests.h"
#include "tests/testing/sqlite_scratch.h"

namespace oldex::server {
namespace {

// A session "s" on a fresh SQLite file, and the paper's data (seed 1) as one Train request per
// repetition.
class SessionTest : public testing::SqliteScratch {
 protected:
  void SetUp() override {
    SqliteScratch::SetUp();
    if (HasFatalFailure()) return;
    auto config = NormalizeConfig({}, limits_);
    ASSERT_TRUE(config.ok()) << config.status();
    config_ = *config;
    auto stored = store_->CreateSession("s", config_.SerializeAsString(), 0);
    ASSERT_TRUE(stored.ok()) << stored.status();
    stored_ = *stored;
    session_ = std::make_unique<Session>(stored_, config_, limits_);
    requests_ = testing::PaperIterations("s", {.seed = 1});
  }
  void TearDown() override {
    session_.reset();
    SqliteScratch::TearDown();
  }
  // Trains requests [0, n).
  void TrainFirst(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto trained = session_->Train(requests_[i], *store_);
      ASSERT_TRUE(trained.ok()) << trained.status();
    }
  }
  // A sequence of request `r` without its label, to classify.
  v1::JointSequence Query(std::size_t r, int k) const {
    v1::JointSequence q = requests_[r].sequences(k);
    q.clear_label();
    return q;
  }

  Limits limits_;
  v1::SessionConfig config_;
  StoredSession stored_;
  std::unique_ptr<Session> session_;
  std::vector<v1::TrainRequest> requests_;
};

using SessionClassify = SessionTest;

// The path names the served tree's tests from the root to the leaf reached, each as
// Tree::DescribeTest renders it, and which way the sequence went.
TEST_F(SessionClassify, ThePathIsTheServedTreesTestsFromTheRootToTheLeaf) {
  TrainFirst(6);
  std::size_t steps = 0;
  for (int k = 0; k < requests_[6].sequences_size(); ++k) {
    const auto r = session_->Classify(Query(6, k), std::nullopt);
    ASSERT_TRUE(r.ok()) << r.status();
    const auto snap = session_->snapshot();
    const iti::Tree& tree = *snap->models->contexts[static_cast<std::size_t>(r->context())].tree;
    std::uint32_t node = 0;
    for (const v1::PathStep& step : r->path()) {
      ASSERT_FALSE(tree.nodes()[node].is_leaf);
      EXPECT_EQ(step.test(), tree.DescribeTest(tree.nodes()[node].test));
      node = step.passed() ? tree.nodes()[node].left : tree.nodes()[node].right;
    }
    EXPECT_TRUE(tree.nodes()[node].is_leaf);
    steps += static_cast<std::size_t>(r->path_size());
  }
  EXPECT_GT(steps, 0u);
}

// A frame lost in the middle of a sequence is interpolated at Classify exactly as in training
// (OLDEX's Compensate along the session's frames): the answer equals the one for the sequence
// with the interpolated value written in.  The case is chosen so that the interpolated value
// passes a test on that very frame, where a missing value would fail it.
TEST_F(SessionClassify, AFrameLostInTheMiddleIsInterpolatedAsInTraining) {
  TrainFirst(4);
  Session& session = *session_;
  const auto& requests = requests_;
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

// A request trained again (a retry) is acknowledged as duplicates and changes nothing.
TEST_F(SessionTest, ARetriedRequestIsAcknowledgedAndTrainedOnce) {
  TrainFirst(2);
  const auto before = session_->snapshot();
  const auto again = session_->Train(requests_[1], *store_);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->accepted(), 0u);
  EXPECT_EQ(again->duplicates(), static_cast<std::uint32_t>(requests_[1].sequences_size()));
  const auto after = session_->snapshot();
  EXPECT_EQ(after->sequences, before->sequences);
  EXPECT_EQ(after->iterations_ended, before->iterations_ended);
}

// A snapshot is immutable: training on does not change one already taken, and the next one
// has the new iteration.
TEST_F(SessionTest, ASnapshotTakenBeforeTrainingStaysAsItWas) {
  TrainFirst(3);
  const std::shared_ptr<const Snapshot> old = session_->snapshot();
  const int iterations = old->iterations_ended;
  const std::uint64_t sequences = old->sequences;
  const iti::Tree tree = *old->models->contexts.back().tree;
  TrainFirst(6);  // requests 0..2 again (duplicates), then 3..5
  EXPECT_EQ(old->iterations_ended, iterations);
  EXPECT_EQ(old->sequences, sequences);
  EXPECT_TRUE(*old->models->contexts.back().tree == tree);
  EXPECT_EQ(session_->snapshot()->iterations_ended, iterations + 3);
}

// A session rebuilt from its stored log (as the server does at start-up) has the same contexts
// and classifies every query the same way.
TEST_F(SessionTest, ReplayingTheStoredLogGivesTheSameAnswers) {
  TrainFirst(8);
  Session rebuilt(stored_, config_, limits_);
  std::vector<LogRecord> log;
  ASSERT_TRUE(store_
                  ->ReadLog(stored_.id, 0,
                            [&](const LogRecord& r) {
                              log.push_back(r);
                              return absl::OkStatus();
                            })
                  .ok());
  ASSERT_FALSE(log.empty());
  for (const LogRecord& r : log) ASSERT_TRUE(rebuilt.Replay(r).ok());
  rebuilt.FinishReplay();
  const auto a = session_->snapshot(), b = rebuilt.snapshot();
  EXPECT_EQ(b->iterations_ended, a->iterations_ended);
  EXPECT_EQ(b->sequences, a->sequences);
  ASSERT_EQ(b->models->contexts.size(), a->models->contexts.size());
  for (std::size_t c = 0; c < a->models->contexts.size(); ++c) {
    EXPECT_TRUE(*b->models->contexts[c].tree == *a->models->contexts[c].tree) << "context " << c;
  }
  for (int k = 0; k < requests_[8].sequences_size(); ++k) {
    const auto want = session_->Classify(Query(8, k), std::nullopt);
    const auto got = rebuilt.Classify(Query(8, k), std::nullopt);
    ASSERT_TRUE(want.ok() && got.ok());
    EXPECT_EQ(got->SerializeAsString(), want->SerializeAsString()) << "query " << k;
  }
}

}  // namespace
}  // namespace oldex::server
