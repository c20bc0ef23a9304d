#include "thread_pool.hpp"

#include <algorithm>

namespace auvtune::studies {

ThreadPool::ThreadPool(int threads) {
  for (int i = 0; i < std::max(1, threads); ++i) workers_.emplace_back([this] { work(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
  }
  has_work_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::parallel_for(size_t n, const std::function<void(size_t)>& job) {
  if (n == 0) return;
  Batch batch{&job, n, nullptr};
  {
    std::lock_guard lk(mu_);
    for (size_t i = 0; i < n; ++i) queue_.push_back({&batch, i});
  }
  has_work_.notify_all();
  std::unique_lock lk(mu_);
  batch_done_.wait(lk, [&] { return batch.remaining == 0; });
  if (batch.error) std::rethrow_exception(batch.error);
}

void ThreadPool::work() {
  for (;;) {
    Item item;
    {
      std::unique_lock lk(mu_);
      has_work_.wait(lk, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left
      item = queue_.front();
      queue_.pop_front();
    }
    std::exception_ptr error;
    try {
      (*item.batch->job)(item.index);
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard lk(mu_);
    if (error && !item.batch->error) item.batch->error = error;
    if (--item.batch->remaining == 0) batch_done_.notify_all();
  }
}

}  // namespace auvtune::studies
