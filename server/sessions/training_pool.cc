#include "server/sessions/training_pool.h"

#include "server/sessions/thread_priority.h"

namespace oldex::server {

TrainingPool::TrainingPool(std::size_t threads) {
  threads_.reserve(threads);
  for (std::size_t i = 0; i < threads; ++i) threads_.emplace_back([this] { Loop(); });
}

TrainingPool::~TrainingPool() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void TrainingPool::Run(std::function<void()> job) {
  {
    std::lock_guard lock(mu_);
    due_.push_back(std::move(job));
  }
  cv_.notify_one();
}

void TrainingPool::RunAfter(Clock::duration delay, std::function<void()> job) {
  {
    std::lock_guard lock(mu_);
    timed_.emplace(Clock::now() + delay, std::move(job));
  }
  cv_.notify_all();  // a sleeper may have to wake earlier than it planned
}

void TrainingPool::Loop() {
  LowerForIngest();
  std::unique_lock lock(mu_);
  for (;;) {
    const auto now = Clock::now();
    while (!timed_.empty() && timed_.begin()->first <= now) {
      due_.push_back(std::move(timed_.begin()->second));
      timed_.erase(timed_.begin());
    }
    if (!due_.empty()) {
      std::function<void()> job = std::move(due_.front());
      due_.pop_front();
      lock.unlock();
      job();
      job = nullptr;  // whatever it holds goes before the lock is taken again
      lock.lock();
      continue;
    }
    if (stopping_) return;
    if (timed_.empty()) {
      cv_.wait(lock);
    } else {
      cv_.wait_until(lock, timed_.begin()->first);
    }
  }
}

}  // namespace oldex::server
