// A fixed set of worker threads that run batches of independent jobs. Several callers may submit
// at once (the starts of a tune, side by side); jobs run in the order they were submitted, so the
// cores are shared between the callers and never exceed the pool's size.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace auvtune::studies {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Runs job(0) ... job(n - 1) on the workers and returns when all have ended; the first
  // exception a job throws is rethrown here (the batch's other jobs still run).
  void parallel_for(size_t n, const std::function<void(size_t)>& job);
  int size() const { return static_cast<int>(workers_.size()); }

 private:
  struct Batch {
    const std::function<void(size_t)>* job;
    size_t remaining;
    std::exception_ptr error;
  };
  struct Item {
    Batch* batch;
    size_t index;
  };
  void work();
  std::mutex mu_;
  std::condition_variable has_work_, batch_done_;
  std::deque<Item> queue_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace auvtune::studies
