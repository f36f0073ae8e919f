// training_pool.h — the threads that train for streaming calls.
//
//   TrainingPool pool(8);
//   pool.Run([&] { session.TrainMany(requests, store); });
//   pool.RunAfter(std::chrono::milliseconds(30), [&] { ResumePacedStream(); });
//
// StreamTrain and RobotLink run as gRPC callback reactors (train_stream.h,
// robot_link_service.h): their reactions only queue messages and hand the training — which waits
// for the group commit's sync — to these threads, so a hundred streams need a handful of threads
// instead of two each.  The server has one pool for both.  Each thread lowers its
// priority once (thread_priority.h), so Classify, on gRPC's callback threads, runs first.
//
// Jobs run in the order they became due; a job may block (a commit), which holds its thread
// only.  The destructor runs every job already due, drops timed ones not yet due, and joins.
// Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace oldex::server {

class TrainingPool {
 public:
  using Clock = std::chrono::steady_clock;

  // REQUIRES: threads >= 1.
  explicit TrainingPool(std::size_t threads);
  ~TrainingPool();
  TrainingPool(const TrainingPool&) = delete;
  TrainingPool& operator=(const TrainingPool&) = delete;

  // Run queues `job` to run as soon as a thread is free.
  void Run(std::function<void()> job);
  // RunAfter queues `job` to run once `delay` has passed.
  void RunAfter(Clock::duration delay, std::function<void()> job);

  std::size_t size() const { return threads_.size(); }

 private:
  void Loop();

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> due_;
  std::multimap<Clock::time_point, std::function<void()>> timed_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace oldex::server
