// GroupCommit (group_commit.h): who leads, what a batch holds, and the commit window.
#include "server/store/group_commit.h"

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

namespace oldex::server {
namespace {

using std::chrono::steady_clock;

// Batches records the size of every batch committed.
struct Batches {
  std::mutex mu;
  std::vector<std::size_t> sizes;
  void Commit(const std::vector<AppendJob*>& batch) {
    std::lock_guard lock(mu);
    sizes.push_back(batch.size());
  }
};

// RunAll has `n` threads each run one job through `commits`; returns, when all are done, how
// long that took.
steady_clock::duration RunAll(GroupCommit& commits, Batches& batches, int n) {
  const auto t0 = steady_clock::now();
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i) {
    threads.emplace_back([&] {
      AppendJob job;
      commits.Run(job, [&](const std::vector<AppendJob*>& b) { batches.Commit(b); });
      EXPECT_TRUE(job.done);
    });
  }
  for (auto& t : threads) t.join();
  return steady_clock::now() - t0;
}

TEST(GroupCommit, WithoutAWindowALoneJobCommitsAtOnceAndAlone) {
  GroupCommit commits(1024);
  Batches batches;
  EXPECT_LT(RunAll(commits, batches, 1), std::chrono::seconds(10));  // nothing held it
  EXPECT_EQ(batches.sizes, std::vector<std::size_t>{1});
}

TEST(GroupCommit, EveryJobIsCommittedOnceWhateverTheBatches) {
  GroupCommit commits(4);  // at most 4 jobs a commit
  Batches batches;
  RunAll(commits, batches, 32);
  std::size_t total = 0;
  for (std::size_t s : batches.sizes) {
    EXPECT_GE(s, 1u);
    EXPECT_LE(s, 4u);
    total += s;
  }
  EXPECT_EQ(total, 32u);
}

TEST(GroupCommit, AWindowPutsTheJobsThatArriveDuringItIntoOneCommit) {
  GroupCommit commits(1024);
  const auto window = std::chrono::seconds(2);  // the three threads start well within it
  commits.SetWindow(window);
  Batches batches;
  EXPECT_GE(RunAll(commits, batches, 3), window);
  EXPECT_EQ(batches.sizes, std::vector<std::size_t>{3});
}

TEST(GroupCommit, AFullBatchEndsTheWindow) {
  GroupCommit commits(3);
  const auto window = std::chrono::seconds(60);  // far longer than the test may take
  commits.SetWindow(window);
  Batches batches;
  EXPECT_LT(RunAll(commits, batches, 3), window);
  EXPECT_EQ(batches.sizes, std::vector<std::size_t>{3});
}

TEST(GroupCommit, AWindowOfZeroIsNoWindow) {
  GroupCommit commits(1024);
  commits.SetWindow(std::chrono::seconds(60));
  commits.SetWindow(std::chrono::microseconds(0));
  Batches batches;
  EXPECT_LT(RunAll(commits, batches, 1), std::chrono::seconds(60));
  EXPECT_EQ(batches.sizes, std::vector<std::size_t>{1});
}

}  // namespace
}  // namespace oldex::server
