// Tunes submitted over REST (issue 13, "Server and dashboard"; PROTOCOL.md "Tunes"): a tune spec
// validated at submit exactly as `auvtune tune` validates it (scenarios by name only), queued,
// and run one tune at a time on a thread pool of `jobs` threads at nice +10, so the live
// simulation keeps its deadline. Each tune is an ordinary tune folder (studies/tune/tuner.hpp)
// under DATA/tunes/ID/, so `auvtune tune SPEC --out DATA/tunes/ID` resumes or finishes it too,
// plus:
//   request.json   the request body as received
//   status.json    {"id", "status", "name", "controller", "budget", "created", "started",
//                  "finished", "error"}, written at submit, when the tune starts and LAST when
//                  it ends.
// Tunes are resumable (evaluations already in the folder are reused), so a tune found queued or
// running at start-up is queued again. Statuses: queued, running, done, failed, cancelled (by
// cancel(); ended, never resumed).
//
// Ids are random ("t" + 12 hex digits) and only looked up in the in-memory index.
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

#include "studies/tune/spec.hpp"

namespace auvtune::server {

enum class TuneStatus { kQueued, kRunning, kDone, kFailed, kCancelled };
const char* to_string(TuneStatus s);

class TuneStore {
 public:
  using Json = io::Json;
  using Listener = std::function<void(const Json& event)>;

  // jobs: the tune's pool threads; 0 picks one fewer than the usable cores (at least one), so
  // that a core stays free for the live simulation even before the nice value counts.
  // Throws std::runtime_error if data_dir/tunes cannot be made, std::invalid_argument for
  // jobs < 0.
  TuneStore(std::filesystem::path data_dir, std::string config_dir, int jobs);
  // Stops: the running tune abandons its evaluation under way and stays resumable on disk.
  ~TuneStore();
  TuneStore(const TuneStore&) = delete;
  TuneStore& operator=(const TuneStore&) = delete;

  // body: {"spec": {...a tune spec, config/tunes/README.md...}}. Scenarios are names from
  // config/scenarios/ (no paths). Throws engine::ConfigError naming the field ("spec", an unknown
  // key, or "spec.<field>" as `auvtune tune` names it) and creates nothing.
  // Returns {"id", "status", "budget"}.
  Json submit(const Json& body);

  // {"tunes": [{"id", "status", "name", "controller", "budget", "done", "best", "created",
  // "finished"}]}, oldest first.
  Json list() const;
  // status_fields + {"progress": {"done", "total", "reused", "elapsed_s", "evals_per_s",
  // "eta_s"}, "spec", "best", "start", "convergence": {"n", "objective", "feasible",
  // "best_so_far"}, "pareto"}: best and start as best.json holds them (objective, parameters,
  // set, ...; null before the first feasible evaluation), pareto as {"columns", "rows"} of
  // pareto.csv once a Pareto tune is done (else null). Empty if the id is unknown.
  std::optional<Json> get(const std::string& id) const;
  // The folder of a tune, with its status: what an experiment report's tuning section reads
  // (GET /api/experiments/{id}/report?tune=ID). Empty if the id is unknown.
  std::optional<std::pair<std::filesystem::path, TuneStatus>> folder_of(const std::string& id) const;
  enum class CancelResult { kCancelled, kCancelling, kNotFound, kFinal };
  // Queued: dequeued and "cancelled" at once. Running: stops at its next evaluation's runs'
  // next control sample, then "cancelled" (its evaluations stay in the folder). Ended: kFinal.
  CancelResult cancel(const std::string& id);

  // On every status change and every progress interval (0.5 s), never with the lock held:
  // {"event": "tune", "id", "status", "done", "total", "best", "evals_per_s", "eta_s"}.
  void set_listener(Listener f);

  // For tests: true once nothing is queued or running.
  bool wait_idle(std::chrono::milliseconds timeout);

 private:
  struct Progress {
    uint64_t done = 0, total = 0, reused = 0;
    std::optional<double> best;
    double elapsed_s = 0.0, evals_per_s = 0.0, eta_s = 0.0;
  };
  struct Entry {
    std::string id;
    std::filesystem::path dir;
    std::shared_ptr<const studies::tune::TuneSpec> spec;
    TuneStatus status = TuneStatus::kQueued;
    std::string created;
    Json started, finished, error;
    Progress progress;
  };

  void load_existing();
  void tune_main();
  void run_one(const std::string& id);
  uint64_t budget_of(const Entry& e) const;
  Json status_fields(const Entry& e) const;
  void write_status(const Entry& e) const;
  void emit(const Entry& e);
  // best, start, convergence and pareto from the folder.
  Json results_of(const Entry& e) const;

  const std::filesystem::path tunes_dir_;
  const std::string config_dir_;
  const int jobs_;

  mutable std::mutex mu_;
  std::condition_variable work_cv_, idle_cv_;
  std::map<std::string, Entry> entries_;
  std::deque<std::string> queue_;
  bool busy_ = false;
  std::string running_id_;
  mutable std::map<std::string, Json> results_cache_;  // ended tunes' results
  Listener listener_;
  std::atomic<bool> stopping_{false};
  // The running tune's cancel flag (TuneOptions::cancel): set by cancel() or the shutdown.
  std::atomic<bool> abort_run_{false};
  std::thread thread_;
};

}  // namespace auvtune::server
