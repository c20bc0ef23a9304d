// Sweeps submitted over REST (issue 6, "Server"; PROTOCOL.md "Sweeps"): a spec validated at
// submit exactly as `auvtune sweep run` validates it, queued, and run one sweep at a time on a
// pool of `workers` threads (the experiment workers' count) at nice +10, so the live simulation
// keeps its deadline. Each sweep is an ordinary sweep folder (studies/sweep/sweep_dir.hpp) under
// DATA/sweeps/ID/, so `auvtune sweep run` and `merge` read it too, plus:
//   request.json   the request body as received
//   status.json    {"id", "status", "name", "runs", "created", "started", "finished", "error"},
//                  written at submit, when the sweep starts and LAST when it ends.
// Sweeps are resumable, so a sweep found queued or running at start-up (the server was stopped
// or killed) is queued again and resumes where it was: finished runs are kept, torn lines redone.
// Statuses: queued, running, done, failed, cancelled (by cancel(); ended, never resumed).
//
// Ids are random ("s" + 12 hex digits) and only looked up in the in-memory index.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "studies/sweep/spec.hpp"

namespace auvtune::server {

enum class SweepStatus { kQueued, kRunning, kDone, kFailed, kCancelled };
const char* to_string(SweepStatus s);

class SweepStore {
 public:
  using Json = io::Json;
  using Listener = std::function<void(const Json& event)>;

  // Throws std::runtime_error if data_dir/sweeps cannot be made, std::invalid_argument for
  // workers < 0 (0: one per usable core).
  SweepStore(std::filesystem::path data_dir, std::string config_dir, int workers);
  // Stops: the running sweep abandons its runs under way (at their next control sample) and
  // stays resumable on disk.
  ~SweepStore();
  SweepStore(const SweepStore&) = delete;
  SweepStore& operator=(const SweepStore&) = delete;

  // body: {"spec": {...a sweep spec, config/sweeps/README.md...}, "force": false}. The scenario
  // must be a name from config/scenarios/ (no paths: a client must not make the server read its
  // files). Throws engine::ConfigError naming the field ("spec", "force", an unknown key, or
  // "spec.<field>" as `sweep run` names it) and creates nothing. Returns {"id", "status", "runs"}.
  Json submit(const Json& body);

  // {"sweeps": [{"id", "status", "name", "runs", "done", "created", "finished"}]}, oldest first.
  Json list() const;
  // {"id", "status", "name", "runs", "created", "started", "finished", "error", "progress":
  // {"done", "total", "elapsed_s", "runs_per_s", "eta_s"}, "spec", "summary"}: summary is
  // studies::sweep::summary_json over the runs finished so far (null before the first), and its
  // "table" the markdown `sweep run` prints. Empty if the id is unknown.
  std::optional<Json> get(const std::string& id) const;
  enum class CancelResult { kCancelled, kCancelling, kNotFound, kFinal };
  // Queued: dequeued and "cancelled" at once. Running: its runs under way are abandoned at their
  // next control sample and it becomes "cancelled" (kCancelling; the finished runs stay in its
  // folder, and `auvtune sweep run SPEC --out DIR` would resume it). Ended already: kFinal.
  CancelResult cancel(const std::string& id);

  // summary.csv once the sweep is done.
  std::optional<std::filesystem::path> summary_csv_path(const std::string& id) const;

  // On every status change and every progress interval (0.5 s), from the submitting or the
  // sweep thread, never with the lock held: {"event": "sweep", "id", "status", "done", "total",
  // "runs_per_s", "eta_s"}.
  void set_listener(Listener f);

  // For tests: true once nothing is queued or running.
  bool wait_idle(std::chrono::milliseconds timeout);

 private:
  struct Progress {
    uint64_t done = 0, total = 0;  // done counts runs finished by earlier attempts too
    double elapsed_s = 0.0, runs_per_s = 0.0, eta_s = 0.0;
  };
  struct Entry {
    std::string id;
    std::filesystem::path dir;
    std::shared_ptr<const studies::sweep::SweepSpec> spec;
    SweepStatus status = SweepStatus::kQueued;
    std::string created;
    Json started, finished, error;
    Progress progress;
  };

  void load_existing();
  void sweep_main();
  void run_sweep(const std::string& id);
  static Json status_fields(const Entry& e);
  void write_status(const Entry& e) const;
  void emit(const Entry& e);

  const std::filesystem::path sweeps_dir_;
  const std::string config_dir_;
  const int workers_;

  mutable std::mutex mu_;
  std::condition_variable work_cv_, idle_cv_;
  std::map<std::string, Entry> entries_;
  std::deque<std::string> queue_;
  bool busy_ = false;
  std::string running_id_;                         // the sweep on the thread now
  mutable std::map<std::string, Json> summary_cache_;  // ended sweeps' summaries
  Listener listener_;
  std::atomic<bool> stopping_{false};
  // The running sweep's cancel flag (studies/sweep/executor.hpp): set by cancel() or the shutdown.
  std::atomic<bool> abort_run_{false};
  std::thread thread_;
};

}  // namespace auvtune::server
