// Scripted experiments (issue 3, REST "Experiments"; PROTOCOL.md "Experiments"): validated
// synchronously at submit, queued, run at full speed on a worker pool apart from the live
// simulation, and persisted under DATA/experiments/ID/ so that a kill -9 loses nothing finished.
//
// Folder of one experiment, each file written to a temporary name, fsynced, renamed, and the
// folder fsynced (atomic_file.hpp):
//   request.json     the request body as received
//   config.json      the resolved config (io::to_json of the Config the run used)
//   timeseries.csv   the `auvtune run` CSV at timeseries_rate_hz (streamed as timeseries.csv.part)
//   run.mcap         the run recorded as MCAP at the same rate (io/mcap_recording.hpp; streamed
//                    as .run.mcap.tmp-*), the channels of `auvtune run --mcap`
//   result.json      {"metrics", "engine", "timeseries": {"rate_hz", "every", "rows"}}
//   status.json      {"id", "status", "scenario", "controller", "created", "started",
//                     "finished", "error"}: written at submit (queued), when a worker takes the
//                    run (running), and LAST when it ends; done/diverged/failed there mean every
//                    other file is complete.
//   report.html      the report page of the finished run, once the server has rendered it
//                    (store_report); absent until then.
// At start-up every folder whose status.json says queued or running, or has none, is marked
// interrupted. Removal renames the folder to .trash-* first, so a crash mid-delete leaves the
// experiment either whole or gone (the trash is swept at the next start-up).
//
// Ids are random ("e" + 12 hex digits) and only ever looked up in the in-memory index: no file
// system path is built from a client's string.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "io/config_json.hpp"

namespace auvtune::server {

enum class ExperimentStatus { kQueued, kRunning, kDone, kFailed, kDiverged, kInterrupted, kCancelled };
const char* to_string(ExperimentStatus s);

// What one request may cost the server (issue 10): a run's length and its CSV, and the data
// folder as a whole. Each is a `serve` flag; a request over one is refused at submit (422).
struct ExperimentLimits {
  double max_steps = 2e7;                  // physics steps per run: 20,000 s at 1 ms (--max-steps)
  double max_rows = 2e6;                   // CSV rows per run, ~0.4 GB (--max-rows)
  double max_data_bytes = 20.0 * (1ull << 30);  // the data folder with every run's CSV (--max-data-bytes)
  // The longest row the CSV writer makes in practice (21 columns, %.6f): 198 bytes on the paper
  // run, 264 with every position and angle in the thousands.
  static constexpr double kCsvRowBytes = 264.0;
  // run.mcap (zstd) per recorded sample, and its fixed part (the schemas, the vehicle's mesh in
  // /scene, the metrics): 263 and 443 bytes a sample were measured at 100 Hz on the paper run
  // and on pool-realistic with the adaptive controller, about 150 KB fixed.
  static constexpr double kMcapRowBytes = 1024.0;
  static constexpr double kMcapFixedBytes = 512.0 * 1024.0;
};

class ExperimentStore {
 public:
  using Json = io::Json;
  using Listener = std::function<void(const Json& event)>;

  // data_dir: results go under data_dir/experiments/<id>/ (created if missing). config_dir: the
  // project's config/ folder (vehicle.json, ..., scenarios/*.json). workers: size of the pool
  // (0 = std::thread::hardware_concurrency()). Scans data_dir/experiments/ and marks unfinished
  // runs interrupted. Throws std::runtime_error if either directory is unusable, or
  // std::invalid_argument for workers < 0.
  ExperimentStore(std::filesystem::path data_dir, std::string config_dir, int workers,
                  ExperimentLimits limits = {});
  // Stops accepting work; running runs are abandoned at their next control sample and recorded
  // as interrupted, queued ones stay queued on disk (so the next start-up shows them
  // interrupted, as after a crash); joins the workers. No listener calls once stopping.
  ~ExperimentStore();
  ExperimentStore(const ExperimentStore&) = delete;
  ExperimentStore& operator=(const ExperimentStore&) = delete;

  // body: {"scenario": NAME, "controller": "pid"|"adaptive", "overrides": {"PATH": VALUE, ...},
  // "timeseries_rate_hz": 100}. "scenario" is required and must be the stem of a file in
  // config_dir/scenarios/; the rest are optional: the controller defaults to the one the config
  // names, overrides use the paths of `auvtune run --set` and are applied in order, then the
  // controller; timeseries_rate_hz must be in (0, control rate] and divide it whole (1000/N at
  // 1 kHz); if absent it is 100 Hz, or the largest whole divisor of the control rate below that.
  // Throws engine::ConfigError naming the field ("scenario", "controller", "timeseries_rate_hz",
  // "overrides.<config path>", or the unknown key) and creates nothing; also for a request over
  // the limits (field "scenario.duration" for the steps, "timeseries_rate_hz" for the rows and
  // the data folder's bytes, each message naming the limit and its flag). Throws
  // std::runtime_error if the files cannot be written (nothing is left behind either).
  // Returns the new id; the run is queued.
  std::string submit(const Json& body);

  // {"experiments": [{"id", "status", "scenario", "controller", "created", "finished"}, ...]}
  // in order of creation. Times are RFC 3339 UTC strings (microseconds); finished is null until
  // the run ends (and stays null for interrupted runs, which never finished).
  Json list() const;
  // {"id", "status", "scenario", "controller", "created", "started", "finished", "error",
  //  "request", "config", "metrics", "engine", "timeseries"}; metrics, engine and timeseries are
  // null until the run has ended with a result (done, diverged; failed or interrupted only if the
  // result was written). Empty if the id is not in the index.
  std::optional<Json> get(const std::string& id) const;
  // The CSV, once the run has ended and the file exists. The file can vanish if the experiment
  // is removed concurrently; callers must treat a failed open as not found.
  std::optional<std::filesystem::path> timeseries_path(const std::string& id) const;
  // run.mcap likewise (GET /api/experiments/{id}/run.mcap).
  std::optional<std::filesystem::path> mcap_path(const std::string& id) const;

  // The report page cached for a run that has ended (report.html in its folder, written by
  // store_report), if there is one. As with timeseries_path, the file can vanish if the
  // experiment is removed concurrently: callers must treat a failed open as not found.
  std::optional<std::filesystem::path> report_path(const std::string& id) const;
  // Caches `html` as the run's report.html, atomically (write_file_atomic: a reader sees the old
  // page or the whole new one, never a torn one), and returns its path. The folder's removal
  // deletes it with the rest. Throws std::out_of_range if the id is not in the index, or the
  // experiment was removed while the page was written; std::invalid_argument if the run has not
  // ended (queued or running: there is no result to picture); std::runtime_error if the file
  // cannot be written.
  std::filesystem::path store_report(const std::string& id, const std::string& html);

  enum class RemoveResult { kRemoved, kNotFound };
  // Queued: dequeued and removed. Running: cancelled, and removed once its worker has let go of
  // it (at its next control sample). Otherwise the folder is deleted. Throws std::runtime_error
  // if the folder cannot be moved away (nothing changes then).
  RemoveResult remove(const std::string& id);

  enum class CancelResult { kCancelled, kCancelling, kFinal, kNotFound };
  // Queued: dequeued and recorded cancelled at once (kCancelled). Running: asked to stop; the
  // worker records it cancelled at its next control sample (kCancelling). Ended: kFinal.
  // A cancelled run keeps its request and config, not its partial CSV.
  CancelResult cancel(const std::string& id);

  // Called on every status change, from the submitting thread (queued) or a worker thread,
  // never with the store's lock held: {"event": "experiment", "id", "status"}. Exceptions it
  // throws are swallowed (logged to stderr) so they cannot kill a worker.
  void set_listener(Listener f);

  // For tests: true once nothing is queued or running (files and in-memory status are final by
  // then; the last listener call may still be in flight).
  bool wait_idle(std::chrono::milliseconds timeout);

 private:
  struct Job;
  struct Entry {
    std::string id;
    std::filesystem::path dir;  // experiments_dir_/id, id server-generated
    long seq = 0;               // creation order
    ExperimentStatus status = ExperimentStatus::kQueued;
    Json scenario, controller;  // strings, or null when a recovered folder lacks them
    std::string created;
    Json started, finished, error;   // string or null
    std::shared_ptr<const Job> job;  // set while queued
    // Set by cancel() or remove(); the running worker polls it at every control sample.
    std::shared_ptr<std::atomic<bool>> cancel = std::make_shared<std::atomic<bool>>(false);
    double reserved_bytes = 0.0;  // the CSV and MCAP it may write, while queued or running
  };

  void load_existing();
  void worker_main();
  void run_one(Entry snapshot, const Job& job);
  // Records the end of a run in memory (after status.json is on disk) and wakes wait_idle.
  void finish(const Entry& snapshot);
  void emit(const std::string& id, ExperimentStatus status);
  // Bytes under the data folder now, plus what the queued and running runs may still write.
  double data_bytes_committed() const;

  const std::filesystem::path data_dir_;
  const std::filesystem::path experiments_dir_;
  const std::string config_dir_;
  const ExperimentLimits limits_;

  mutable std::mutex mu_;
  std::condition_variable work_cv_;  // queue_ non-empty or stopping_
  std::condition_variable idle_cv_;  // queued_ == 0 and running_ == 0
  std::map<std::string, Entry> entries_;
  std::deque<std::string> queue_;  // ids in run order; an entry joins it just after "queued"
  int queued_ = 0;                 // entries with status queued (in queue_ or about to be)
  int running_ = 0;
  long next_seq_ = 0;
  Listener listener_;
  // Atomic so a running simulation can poll it at every sample without the lock; written with
  // the lock held so the condition variables cannot miss it.
  std::atomic<bool> stopping_{false};
  std::vector<std::thread> workers_;
};

}  // namespace auvtune::server
