#include "executor.hpp"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

namespace auvtune::studies::sweep {

int usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void execute(const SweepSpec& spec, const std::vector<uint64_t>& todo, ResultsFile& out,
             const std::filesystem::path& timeseries_dir, const ExecuteOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int jobs =
      std::max<int>(1, std::min<uint64_t>(options.jobs > 0 ? options.jobs : usable_cores(),
                                          std::max<size_t>(todo.size(), 1)));
  std::atomic<size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::condition_variable cv;
  uint64_t done = 0;
  std::exception_ptr error;

  auto cancelled = [&] { return options.cancel && options.cancel->load(); };
  auto worker = [&] {
    for (;;) {
      if (stop.load() || cancelled()) return;
      const size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      try {
        out.append(run_one(spec, todo[k], timeseries_dir, options.cancel));
      } catch (const RunAbandoned&) {
        return;  // cancelled mid-run: nothing to record
      } catch (...) {
        std::lock_guard lk(mu);
        if (!error) error = std::current_exception();
        stop = true;
        cv.notify_all();
        return;
      }
      std::lock_guard lk(mu);
      ++done;
      cv.notify_all();
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(jobs);
  for (int i = 0; i < jobs; ++i) threads.emplace_back(worker);

  {
    std::unique_lock lk(mu);
    const auto interval = std::chrono::duration<double>(options.progress_interval_s);
    while (done < todo.size() && !stop && !cancelled()) {
      cv.wait_for(lk, interval, [&] { return done == todo.size() || stop.load() || cancelled(); });
      if (options.on_progress) {
        const Progress p{
            done, todo.size(),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
        lk.unlock();
        options.on_progress(p);
        lk.lock();
      }
    }
  }
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace auvtune::studies::sweep
