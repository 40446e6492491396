#pragma once
// A fixed set of threads that run one job at a time: run(job) calls job(0) on the calling thread and
// job(1) .. job(size() - 1) on the pool's threads, and returns when all have returned. For work split
// into a few parts per call, many calls per second (the EDT's passes), where starting threads per call
// would cost more than the parts.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "scrollgrid/base/check.h"

namespace scrollgrid {

class WorkerPool {
 public:
  explicit WorkerPool(int size) {
    SCROLLGRID_CHECK(size >= 1, "WorkerPool: at least one worker (the calling thread)");
    for (int i = 1; i < size; ++i) threads_.emplace_back([this, i] { serve(i); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    start_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int size() const { return static_cast<int>(threads_.size()) + 1; }

  // Not reentrant: one caller at a time.
  void run(const std::function<void(int)>& job) {
    if (threads_.empty()) {
      job(0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = &job;
      pending_ = static_cast<int>(threads_.size());
      generation_.fetch_add(1, std::memory_order_release);
    }
    start_.notify_all();
    job(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
  }

 private:
  void serve(int index) {
    std::uint64_t seen = 0;
    for (;;) {
      // Jobs often come in bursts (the passes of one update): poll a little before sleeping, since
      // waking a sleeping thread can take longer than a job.
      const auto spin_end = std::chrono::steady_clock::now() + kSpin;
      while (generation_.load(std::memory_order_acquire) == seen &&
             std::chrono::steady_clock::now() < spin_end) {
      }
      const std::function<void(int)>* job = nullptr;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        start_.wait(lock, [&] { return stop_ || generation_.load(std::memory_order_relaxed) != seen; });
        if (stop_) return;
        seen = generation_.load(std::memory_order_relaxed);
        job = job_;
      }
      (*job)(index);
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(int)>* job_ = nullptr;
  static constexpr std::chrono::microseconds kSpin{100};
  std::atomic<std::uint64_t> generation_{0};
  int pending_ = 0;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace scrollgrid
