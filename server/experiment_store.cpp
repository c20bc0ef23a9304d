#include "experiment_store.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <random>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/csv_writer.hpp"
#include "io/mcap_recording.hpp"
#include "io/results_json.hpp"
#include "runner.hpp"
#include "experiment_request.hpp"
#include "store_ids.hpp"

namespace auvtune::server {
using io::fsync_directory;
using io::rename_atomic;
using io::write_file_atomic;

namespace fs = std::filesystem;
using engine::ConfigError;
using Json = io::Json;

// What a worker needs to run one experiment; built at submit, so a run never fails validation.
struct ExperimentStore::Job {
  engine::Config cfg;
  long every = 1;        // a CSV row every `every` control samples
  double rate_hz = 0.0;  // the resulting timeseries rate
};

// Thrown out of the sample callback when a client cancels the run.
struct CancelledByClient {};

namespace {

constexpr const char* kStatusFile = "status.json";
constexpr const char* kRequestFile = "request.json";
constexpr const char* kConfigFile = "config.json";
constexpr const char* kResultFile = "result.json";
constexpr const char* kCsvFile = "timeseries.csv";
constexpr const char* kCsvPartFile = "timeseries.csv.part";
constexpr const char* kMcapFile = "run.mcap";  // written as .run.mcap.tmp-* (mcap_writer.hpp)
constexpr const char* kReportFile = "report.html";
constexpr const char* kTrashPrefix = ".trash-";

// Thrown out of the sample callback to stop a run when the store shuts down: run_to_end has no
// cancellation of its own, and unwinding through it is clean (RAII all the way).
struct Abandoned {};

bool is_final(ExperimentStatus s) {
  return s != ExperimentStatus::kQueued && s != ExperimentStatus::kRunning;
}

std::optional<ExperimentStatus> status_from_string(const std::string& s) {
  for (auto st :
       {ExperimentStatus::kQueued, ExperimentStatus::kRunning, ExperimentStatus::kDone,
        ExperimentStatus::kFailed, ExperimentStatus::kDiverged, ExperimentStatus::kInterrupted,
        ExperimentStatus::kCancelled}) {
    if (s == to_string(st)) return st;
  }
  return std::nullopt;
}

std::string random_suffix() { return new_id('e').substr(1); }

// Temporaries of an interrupted write (".status.json.tmp-*", the CSV part) in a folder being
// marked interrupted: nothing will ever finish them.
void sweep_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name == kCsvPartFile ||
        (name.size() > 1 && name[0] == '.' && name.find(".tmp-") != std::string::npos)) {
      std::error_code rm;
      fs::remove(it->path(), rm);
    }
  }
}

void log_error(const std::string& what) { std::fprintf(stderr, "experiments: %s\n", what.c_str()); }

}  // namespace

const char* to_string(ExperimentStatus s) {
  switch (s) {
    case ExperimentStatus::kQueued:
      return "queued";
    case ExperimentStatus::kRunning:
      return "running";
    case ExperimentStatus::kDone:
      return "done";
    case ExperimentStatus::kFailed:
      return "failed";
    case ExperimentStatus::kDiverged:
      return "diverged";
    case ExperimentStatus::kInterrupted:
      return "interrupted";
    case ExperimentStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

namespace {

Json status_json(const std::string& id, ExperimentStatus status, const Json& scenario,
                 const Json& controller, const std::string& created, const Json& started,
                 const Json& finished, const Json& error) {
  Json j;
  j["id"] = id;
  j["status"] = to_string(status);
  j["scenario"] = scenario;
  j["controller"] = controller;
  j["created"] = created;
  j["started"] = started;
  j["finished"] = finished;
  j["error"] = error;
  return j;
}

// status.json of an entry (ExperimentStore::Entry, private; hence the template).
template <class Entry>
std::string status_text(const Entry& e) {
  return status_json(e.id, e.status, e.scenario, e.controller, e.created, e.started, e.finished,
                     e.error)
             .dump(2) +
         "\n";
}

}  // namespace

ExperimentStore::ExperimentStore(fs::path data_dir, std::string config_dir, int workers,
                                 ExperimentLimits limits)
    : data_dir_(std::move(data_dir)),
      experiments_dir_(data_dir_ / "experiments"),
      config_dir_(std::move(config_dir)),
      limits_(limits) {
  if (workers < 0) throw std::invalid_argument("workers must be >= 0 (0: one per core)");
  // A missing config folder is the server's misconfiguration; found now, it cannot pass for a
  // client's bad scenario name later.
  if (!fs::is_directory(fs::path(config_dir_) / "scenarios"))
    throw std::runtime_error("config directory " + config_dir_ + " has no scenarios/ folder");
  std::error_code ec;
  fs::create_directories(experiments_dir_, ec);
  if (ec)
    throw std::runtime_error("cannot create " + experiments_dir_.string() + ": " + ec.message());
  fsync_directory(data_dir_);
  load_existing();

  const int n = workers > 0 ? workers : std::max(1u, std::thread::hardware_concurrency());
  try {
    for (int i = 0; i < n; ++i) workers_.emplace_back([this] { worker_main(); });
  } catch (...) {
    {
      std::lock_guard lk(mu_);
      stopping_ = true;
    }
    work_cv_.notify_all();
    for (auto& t : workers_) t.join();
    throw;
  }
}

ExperimentStore::~ExperimentStore() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  for (auto& t : workers_) t.join();
}

void ExperimentStore::load_existing() {
  std::vector<Entry> found;
  std::error_code ec;
  fs::directory_iterator it(experiments_dir_, ec), end;
  if (ec)
    throw std::runtime_error("cannot read " + experiments_dir_.string() + ": " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec)
      throw std::runtime_error("cannot read " + experiments_dir_.string() + ": " + ec.message());
    const std::string name = it->path().filename().string();
    std::error_code e2;
    if (name.rfind(kTrashPrefix, 0) == 0) {
      fs::remove_all(it->path(), e2);  // a removal cut short by a crash
      continue;
    }
    if (!looks_like_id(name, 'e') || !it->is_directory(e2)) continue;

    Entry e;
    e.id = name;  // from our own listing, and shaped like an id
    e.dir = experiments_dir_ / name;
    const std::optional<Json> st = io::read_json_file(e.dir / kStatusFile);
    std::optional<ExperimentStatus> status;
    if (st && st->is_object()) {
      const Json s = string_or_null(*st, "status");
      if (s.is_string()) status = status_from_string(s.get<std::string>());
      e.scenario = string_or_null(*st, "scenario");
      e.controller = string_or_null(*st, "controller");
      const Json created = string_or_null(*st, "created");
      if (created.is_string()) e.created = created.get<std::string>();
      e.started = string_or_null(*st, "started");
      e.finished = string_or_null(*st, "finished");
      e.error = string_or_null(*st, "error");
    } else {
      // Killed inside submit, before the first status.json: recover what the other files say.
      if (const auto req = io::read_json_file(e.dir / kRequestFile))
        e.scenario = string_or_null(*req, "scenario");
      if (const auto cfg = io::read_json_file(e.dir / kConfigFile))
        e.controller = string_or_null(*cfg, "controller");
    }
    if (e.created.empty()) {
      const auto mtime = fs::last_write_time(e.dir, e2);
      e.created = e2 ? rfc3339({}) : rfc3339(std::chrono::file_clock::to_sys(mtime));
    }
    // A finished folder can hold one too: a report page being cached when the server died.
    sweep_temporaries(e.dir);
    if (status && is_final(*status)) {
      e.status = *status;
    } else {
      e.status = ExperimentStatus::kInterrupted;
      e.finished = nullptr;
      try {
        write_file_atomic(e.dir / kStatusFile,
                          status_text(e));
      } catch (const std::exception& ex) {
        // Still listed as interrupted; the next start-up tries again.
        log_error(ex.what());
      }
    }
    found.push_back(std::move(e));
  }
  std::sort(found.begin(), found.end(), [](const Entry& a, const Entry& b) {
    return a.created != b.created ? a.created < b.created : a.id < b.id;
  });
  std::lock_guard lk(mu_);
  for (auto& e : found) {
    e.seq = next_seq_++;
    entries_.emplace(e.id, std::move(e));
  }
}

double ExperimentStore::data_bytes_committed() const {
  double bytes = 0.0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(data_dir_, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code e2;
    if (it->is_regular_file(e2)) bytes += static_cast<double>(it->file_size(e2));
  }
  std::lock_guard lk(mu_);
  for (const auto& [id, e] : entries_) bytes += e.reserved_bytes;
  return bytes;
}

std::string ExperimentStore::submit(const Json& body) {
  ExperimentRequest p = prepare_experiment(body, config_dir_, limits_);
  // Counted before anything is written: the folder as it is, what queued and running runs may
  // still add (their partial CSVs are counted twice: the bound errs on the safe side), and this
  // run's CSV at its longest row and its MCAP recording.
  const double committed = data_bytes_committed();
  const double needed = p.csv_bytes + p.mcap_bytes;
  if (committed + needed > limits_.max_data_bytes) {
    request_error("timeseries_rate_hz",
         "= " + fmt_num(p.rate_hz) + " Hz needs up to " + fmt_num(std::ceil(needed)) +
             " bytes of CSV and MCAP and the data folder holds or has promised " + fmt_num(std::ceil(committed)) +
             " of its " + fmt_num(limits_.max_data_bytes) +
             " bytes (this server's --max-data-bytes); valid: a lower rate, a shorter "
             "scenario.duration, or delete experiments first");
  }

  Entry e;
  {
    std::lock_guard lk(mu_);
    if (stopping_) throw std::runtime_error("the experiment store is shutting down");
    e.seq = next_seq_++;
    e.created = now_rfc3339();
  }
  // create_directory is the uniqueness check: of two submits that drew the same id, one wins.
  for (int attempt = 0;; ++attempt) {
    if (attempt == 100) throw std::runtime_error("cannot find a free experiment id");
    std::string id = new_id('e');
    {
      std::lock_guard lk(mu_);
      if (entries_.count(id)) continue;
    }
    std::error_code ec;
    if (fs::create_directory(experiments_dir_ / id, ec)) {
      e.id = std::move(id);
      break;
    }
    // A filesystem_error keeps the errno: a full or read-only disk is told as such (507, 503).
    if (ec) throw fs::filesystem_error("cannot create", experiments_dir_ / id, ec);
  }
  e.dir = experiments_dir_ / e.id;
  e.status = ExperimentStatus::kQueued;
  e.scenario = p.scenario;
  e.controller = engine::to_string(p.cfg.controller);
  try {
    fsync_directory(experiments_dir_);  // the new folder's own entry
    write_file_atomic(e.dir / kRequestFile, p.request_text);
    write_file_atomic(e.dir / kConfigFile, io::to_json(p.cfg).dump(2) + "\n");
    write_file_atomic(e.dir / kStatusFile, status_text(e));
  } catch (const std::exception&) {
    std::error_code ec;
    fs::remove_all(e.dir, ec);
    throw;
  }

  auto job = std::make_shared<Job>();
  job->cfg = std::move(p.cfg);
  job->every = p.every;
  job->rate_hz = p.rate_hz;
  e.job = std::move(job);
  e.reserved_bytes = p.csv_bytes + p.mcap_bytes;
  const std::string id = e.id;
  {
    std::lock_guard lk(mu_);
    entries_.emplace(id, std::move(e));
    ++queued_;
  }
  // Announced before a worker can see it, so no listener hears "running" before "queued"; it is
  // already listed, so a client reacting to the event finds it.
  emit(id, ExperimentStatus::kQueued);
  {
    std::lock_guard lk(mu_);
    // Unless it was removed meanwhile (remove() took it out of the count then).
    if (entries_.count(id)) queue_.push_back(id);
  }
  work_cv_.notify_one();
  return id;
}

void ExperimentStore::worker_main() {
  // Experiments take every core at full speed; nice +10 keeps them off the live deadline.
  lower_thread_priority(10);

  for (;;) {
    Entry snapshot;
    std::shared_ptr<const Job> job;
    {
      std::unique_lock lk(mu_);
      work_cv_.wait(lk, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      const std::string id = queue_.front();
      queue_.pop_front();
      auto it = entries_.find(id);
      if (it == entries_.end()) continue;  // remove() dequeues, so this is only defensive
      --queued_;
      it->second.status = ExperimentStatus::kRunning;
      it->second.started = now_rfc3339();
      job = std::move(it->second.job);
      ++running_;
      snapshot = it->second;
    }
    run_one(std::move(snapshot), *job);
  }
}

void ExperimentStore::run_one(Entry e, const Job& job) {
  auto write_status = [&] {
    write_file_atomic(e.dir / kStatusFile, status_text(e));
  };
  const fs::path part = e.dir / kCsvPartFile;
  try {
    // Announced first: the status changed in memory when the worker took it, whatever the disk
    // says next.
    emit(e.id, ExperimentStatus::kRunning);
    write_status();  // running
    io::CsvWriter csv(part.string(), job.cfg.plant);
    // The recording of the same samples; an exception below removes its temporary.
    static const std::string mesh = io::default_vehicle_mesh();
    io::RecordingOptions rec;
    rec.mesh_obj = mesh;
    io::RunRecording mcap(e.dir / kMcapFile, job.cfg, rec);
    long n = 0, rows = 0;
    engine::Simulation sim(job.cfg);
    const auto t0 = std::chrono::steady_clock::now();
    const engine::RunResult r = engine::run_to_end(sim, [&](const engine::ControlSample& s) {
      if (stopping_.load(std::memory_order_relaxed)) throw Abandoned{};
      if (e.cancel->load(std::memory_order_relaxed)) throw CancelledByClient{};
      if (n++ % job.every == 0) {
        csv.write(s);
        mcap.add(s, sim.controller().telemetry());
        ++rows;
      }
    });
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!csv.close()) throw std::runtime_error("cannot write " + part.string() + " (disk full?)");
    mcap.finish(r);  // renamed into place
    rename_atomic(part, e.dir / kCsvFile);

    Json result;
    result["metrics"] = io::to_json(r.metrics);
    result["engine"] = io::engine_report(r, wall_s, job.cfg);
    result["timeseries"] = {{"rate_hz", job.rate_hz}, {"every", job.every}, {"rows", rows}};
    write_file_atomic(e.dir / kResultFile, result.dump(2) + "\n");

    e.status = r.fault ? ExperimentStatus::kDiverged : ExperimentStatus::kDone;
    e.finished = now_rfc3339();
    write_status();  // the completion record, last
  } catch (const CancelledByClient&) {
    std::error_code ec;
    fs::remove(part, ec);
    e.status = ExperimentStatus::kCancelled;
    e.finished = now_rfc3339();
    e.error = "cancelled by a client";
    try {
      write_status();
    } catch (const std::exception& ex) {
      log_error(ex.what());  // status.json says running: the next start-up marks it interrupted
    }
  } catch (const Abandoned&) {
    std::error_code ec;
    fs::remove(part, ec);
    e.status = ExperimentStatus::kInterrupted;
    try {
      write_status();
    } catch (const std::exception& ex) {
      log_error(ex.what());  // status.json says running: the next start-up marks it interrupted
    }
  } catch (const std::exception& ex) {
    std::error_code ec;
    fs::remove(part, ec);
    e.status = ExperimentStatus::kFailed;
    e.finished = now_rfc3339();
    e.error = ex.what();
    log_error(e.id + " failed: " + ex.what());
    try {
      write_status();
    } catch (const std::exception& ex2) {
      log_error(ex2.what());
    }
  }
  finish(e);
  // Shutting down: nobody should hear about it (emit checks too, this just says why).
  if (e.status != ExperimentStatus::kInterrupted) emit(e.id, e.status);
}

void ExperimentStore::finish(const Entry& e) {
  {
    std::lock_guard lk(mu_);
    if (auto it = entries_.find(e.id); it != entries_.end()) {
      it->second.status = e.status;
      it->second.finished = e.finished;
      it->second.error = e.error;
      it->second.reserved_bytes = 0.0;
    }
    --running_;
  }
  idle_cv_.notify_all();
}

void ExperimentStore::emit(const std::string& id, ExperimentStatus status) {
  Listener f;
  {
    std::lock_guard lk(mu_);
    if (stopping_) return;
    f = listener_;
  }
  if (!f) return;
  const Json event = {{"event", "experiment"}, {"id", id}, {"status", to_string(status)}};
  try {
    f(event);
  } catch (const std::exception& ex) {
    log_error(std::string("listener threw: ") + ex.what());
  } catch (...) {
    log_error("listener threw");
  }
}

Json ExperimentStore::list() const {
  Json items = Json::array();
  std::lock_guard lk(mu_);
  std::vector<const Entry*> v;
  v.reserve(entries_.size());
  for (const auto& [id, e] : entries_) v.push_back(&e);
  std::sort(v.begin(), v.end(), [](const Entry* a, const Entry* b) { return a->seq < b->seq; });
  for (const Entry* e : v) {
    items.push_back({{"id", e->id},
                     {"status", to_string(e->status)},
                     {"scenario", e->scenario},
                     {"controller", e->controller},
                     {"created", e->created},
                     {"finished", e->finished}});
  }
  return {{"experiments", std::move(items)}};
}

std::optional<Json> ExperimentStore::get(const std::string& id) const {
  Json j;
  fs::path dir;
  bool ended;
  {
    std::lock_guard lk(mu_);
    const auto it = entries_.find(id);
    if (it == entries_.end()) return std::nullopt;
    const Entry& e = it->second;
    j = status_json(e.id, e.status, e.scenario, e.controller, e.created, e.started, e.finished,
                    e.error);
    dir = e.dir;
    ended = is_final(e.status);
  }
  // Files are read without the lock: the documents of a finished run never change, and those of
  // a queued or running one are complete before it was listed (request, config).
  j["request"] = io::read_json_file(dir / kRequestFile).value_or(nullptr);
  j["config"] = io::read_json_file(dir / kConfigFile).value_or(nullptr);
  const std::optional<Json> result = ended ? io::read_json_file(dir / kResultFile) : std::nullopt;
  for (const char* key : {"metrics", "engine", "timeseries"}) {
    j[key] =
        result && result->is_object() && result->contains(key) ? (*result)[key] : Json(nullptr);
  }
  std::lock_guard lk(mu_);
  if (!entries_.count(id)) return std::nullopt;  // removed while we read
  return j;
}

std::optional<fs::path> ExperimentStore::timeseries_path(const std::string& id) const {
  std::lock_guard lk(mu_);
  const auto it = entries_.find(id);
  if (it == entries_.end() || !is_final(it->second.status)) return std::nullopt;
  fs::path p = it->second.dir / kCsvFile;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  return p;
}

std::optional<fs::path> ExperimentStore::mcap_path(const std::string& id) const {
  std::lock_guard lk(mu_);
  const auto it = entries_.find(id);
  if (it == entries_.end() || !is_final(it->second.status)) return std::nullopt;
  fs::path p = it->second.dir / kMcapFile;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  return p;
}

std::optional<fs::path> ExperimentStore::report_path(const std::string& id) const {
  std::lock_guard lk(mu_);
  const auto it = entries_.find(id);
  if (it == entries_.end() || !is_final(it->second.status)) return std::nullopt;
  fs::path p = it->second.dir / kReportFile;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  return p;
}

fs::path ExperimentStore::store_report(const std::string& id, const std::string& html) {
  fs::path dir;
  {
    std::lock_guard lk(mu_);
    const auto it = entries_.find(id);
    if (it == entries_.end()) throw std::out_of_range("no experiment " + id);
    if (!is_final(it->second.status))
      throw std::invalid_argument("experiment " + id + " is " + to_string(it->second.status) +
                                  "; a report needs a run that has ended");
    dir = it->second.dir;
  }
  // Written without the lock (a page is megabytes). A remove() meanwhile renames the folder away,
  // so the write fails or lands in the trash; either way the caller hears that it is gone.
  const auto removed = [&] {
    std::lock_guard lk(mu_);
    return entries_.count(id) == 0;
  };
  const fs::path path = dir / kReportFile;
  try {
    write_file_atomic(path, html);
  } catch (const std::exception&) {
    if (removed()) throw std::out_of_range("experiment " + id + " was removed");
    throw;
  }
  if (removed()) throw std::out_of_range("experiment " + id + " was removed");
  return path;
}

ExperimentStore::RemoveResult ExperimentStore::remove(const std::string& id) {
  fs::path trash;
  {
    std::unique_lock lk(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return RemoveResult::kNotFound;
    if (it->second.status == ExperimentStatus::kRunning) {
      // Its worker stops at the next control sample (microseconds away) and then owns nothing
      // in the folder; finish() wakes us.
      it->second.cancel->store(true);
      idle_cv_.wait(lk, [&] {
        it = entries_.find(id);
        return it == entries_.end() || it->second.status != ExperimentStatus::kRunning;
      });
      if (it == entries_.end()) return RemoveResult::kRemoved;  // a concurrent remove won
    }
    // One rename takes the whole folder away, so a crash mid-delete leaves it whole or gone;
    // done under the lock so no worker can pick a queued run up meanwhile.
    trash = experiments_dir_ / (kTrashPrefix + it->second.id + "-" + random_suffix());
    std::error_code ec;
    fs::rename(it->second.dir, trash, ec);
    if (ec)
      throw std::runtime_error("cannot remove " + it->second.dir.string() + ": " + ec.message());
    if (it->second.status == ExperimentStatus::kQueued) {
      --queued_;
      if (const auto q = std::find(queue_.begin(), queue_.end(), id); q != queue_.end())
        queue_.erase(q);
    }
    entries_.erase(it);
  }
  idle_cv_.notify_all();  // the queue may have emptied
  try {
    fsync_directory(experiments_dir_);
  } catch (const std::exception& ex) {
    log_error(ex.what());  // at worst the folder comes back intact after a crash
  }
  std::error_code ec;
  fs::remove_all(trash, ec);
  if (ec)
    log_error("cannot delete " + trash.string() + ": " + ec.message() + " (swept at start-up)");
  return RemoveResult::kRemoved;
}

ExperimentStore::CancelResult ExperimentStore::cancel(const std::string& id) {
  Entry snapshot;
  {
    std::lock_guard lk(mu_);
    const auto it = entries_.find(id);
    if (it == entries_.end()) return CancelResult::kNotFound;
    Entry& e = it->second;
    if (e.status == ExperimentStatus::kRunning) {
      e.cancel->store(true);
      return CancelResult::kCancelling;
    }
    if (e.status != ExperimentStatus::kQueued) return CancelResult::kFinal;
    // Out of the queue under the lock, so no worker can take it meanwhile.
    if (const auto q = std::find(queue_.begin(), queue_.end(), id); q != queue_.end()) queue_.erase(q);
    --queued_;
    e.status = ExperimentStatus::kCancelled;
    e.finished = now_rfc3339();
    e.error = "cancelled by a client";
    e.job.reset();
    e.reserved_bytes = 0.0;
    snapshot = e;
  }
  idle_cv_.notify_all();
  try {
    write_file_atomic(snapshot.dir / kStatusFile,
                      status_text(snapshot));
  } catch (const std::exception& ex) {
    log_error(ex.what());  // status.json says queued: the next start-up marks it interrupted
  }
  emit(id, ExperimentStatus::kCancelled);
  return CancelResult::kCancelled;
}

void ExperimentStore::set_listener(Listener f) {
  std::lock_guard lk(mu_);
  listener_ = std::move(f);
}

bool ExperimentStore::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock lk(mu_);
  return idle_cv_.wait_for(lk, timeout, [&] { return queued_ == 0 && running_ == 0; });
}

}  // namespace auvtune::server
