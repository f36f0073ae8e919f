// The threads that train for streams (server/sessions/training_pool.h): jobs run on the pool's own
// threads, as many at once as it has; timed jobs wait their delay and run in due order; the
// destructor runs every job already due.
#include "server/sessions/training_pool.h"
#include "tests/testing/wait.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace oldex::server {
namespace {

using std::chrono::milliseconds;

TEST(TrainingPool, RunsJobsOnItsThreadsAsManyAtOnceAsItHas) {
  std::mutex mu;
  std::condition_variable cv;
  int running = 0, most = 0, done = 0;
  std::set<std::thread::id> threads;
  {
    TrainingPool pool(3);
    EXPECT_EQ(pool.size(), 3u);
    for (int i = 0; i < 12; ++i) {
      pool.Run([&] {
        std::unique_lock lock(mu);
        threads.insert(std::this_thread::get_id());
        most = std::max(most, ++running);
        cv.notify_all();
        // Blocks like a commit's sync until three run at once (or all that are left do): the
        // others go on on the other threads meanwhile.
        cv.wait_for(lock, std::chrono::seconds(5),
                    [&] { return running == 3 || running + done == 12; });
        --running;
        ++done;
        cv.notify_all();
      });
    }
  }
  EXPECT_EQ(done, 12);
  EXPECT_EQ(most, 3);
  EXPECT_EQ(threads.size(), 3u);
  EXPECT_EQ(threads.count(std::this_thread::get_id()), 0u);
}

TEST(TrainingPool, TimedJobsWaitTheirDelayAndRunInDueOrder) {
  std::mutex mu;
  std::vector<int> order;
  const auto start = TrainingPool::Clock::now();
  std::atomic<TrainingPool::Clock::duration> first_at{};
  {
    TrainingPool pool(1);
    pool.RunAfter(milliseconds(120), [&] {
      std::lock_guard lock(mu);
      order.push_back(3);
    });
    pool.RunAfter(milliseconds(40), [&] {
      first_at = TrainingPool::Clock::now() - start;
      std::lock_guard lock(mu);
      order.push_back(2);
    });
    pool.Run([&] {
      std::lock_guard lock(mu);
      order.push_back(1);
    });
    EXPECT_TRUE(oldex::testing::WaitUntil(
        [&] {
          std::lock_guard lock(mu);
          return order.size() == 3;
        },
        std::chrono::seconds(10)))
        << "the delayed tasks did not run within 10 s";
  }
  EXPECT_EQ(order, (std::vector<int>{1, 2, 3}));
  EXPECT_GE(first_at.load(), milliseconds(40));
}

TEST(TrainingPool, TheDestructorRunsWhatIsDueAndDropsWhatIsNot) {
  std::atomic<int> ran{0};
  {
    TrainingPool pool(1);
    pool.Run([&] { std::this_thread::sleep_for(milliseconds(30)); });
    for (int i = 0; i < 5; ++i) pool.Run([&] { ++ran; });
    pool.RunAfter(std::chrono::hours(1), [&] { ran += 100; });
  }
  EXPECT_EQ(ran, 5);
}

}  // namespace
}  // namespace oldex::server
