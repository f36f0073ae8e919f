// group_commit.h — many callers' appends committed together, in one transaction and one sync.
//
//   GroupCommit commits(1024);
//   AppendJob job{session, &items};
//   commits.Run(job, [&](const std::vector<AppendJob*>& batch) { CommitBatch(batch); });
//   return std::move(job.result);
//
// Run queues the job and returns once a commit holding it has run.  Whoever is first in line
// while no commit runs leads: it takes everything queued (up to `max_batch` jobs) and calls its
// `commit` on that batch; the others sleep, each on its own condition variable, and are woken
// only when their batch is done or when they are first in line to lead the next one.  Every
// caller must pass a `commit` that does the same thing.  Thread-safe.
//
// A commit window (SetWindow) trades latency for fewer, larger commits: the leader holds its
// commit open for the window, and every job queued by then is in it (up to `max_batch`).
// Without one (0, the default) it commits at once.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <vector>

#include "server/store/store.h"

namespace oldex::server {

// AppendJob: one Store::Append call waiting for its commit.
struct AppendJob {
  std::int64_t session = 0;
  const std::vector<AppendItem>* items = nullptr;
  absl::StatusOr<AppendResult> result = AppendResult{};  // set by the commit
  bool done = false;
  std::condition_variable cv;  // woken when done, or when first in line to lead
};

class GroupCommit {
 public:
  explicit GroupCommit(std::size_t max_batch) : max_batch_(max_batch) {}

  // SetWindow applies to the commits led from now on.
  void SetWindow(std::chrono::microseconds window) {
    std::lock_guard lock(mu_);
    window_ = window;
  }

  void Run(AppendJob& job, const std::function<void(const std::vector<AppendJob*>&)>& commit) {
    std::unique_lock lock(mu_);
    queue_.push_back(&job);
    if (holding_ && queue_.size() >= max_batch_) queue_.front()->cv.notify_one();  // the leader
    while (!job.done) {
      if (leader_active_ || queue_.front() != &job) {
        job.cv.wait(lock);
        continue;
      }
      leader_active_ = true;
      Hold(job, lock);
      std::vector<AppendJob*> batch;
      while (!queue_.empty() && batch.size() < max_batch_) {
        batch.push_back(queue_.front());
        queue_.pop_front();
      }
      lock.unlock();
      commit(batch);
      lock.lock();
      leader_active_ = false;
      for (AppendJob* j : batch) {
        j->done = true;
        if (j != &job) j->cv.notify_one();
      }
      if (!queue_.empty()) queue_.front()->cv.notify_one();  // the next leader
    }
  }

 private:
  // Hold keeps the leader `job` waiting for the window (or until the batch is full); caller
  // holds `lock`.
  void Hold(AppendJob& job, std::unique_lock<std::mutex>& lock) {
    if (window_ <= std::chrono::microseconds::zero()) return;
    const auto until = std::chrono::steady_clock::now() + window_;
    holding_ = true;
    while (queue_.size() < max_batch_ &&
           job.cv.wait_until(lock, until) == std::cv_status::no_timeout) {
    }
    holding_ = false;
  }

  const std::size_t max_batch_;
  std::mutex mu_;
  std::chrono::microseconds window_{0};
  bool holding_ = false;  // the leader waits for the window
  std::deque<AppendJob*> queue_;
  bool leader_active_ = false;
};

}  // namespace oldex::server
