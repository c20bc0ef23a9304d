#include "sweep_store.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "store_ids.hpp"
#include "studies/sweep/results.hpp"
#include "studies/sweep/sweep_dir.hpp"

namespace auvtune::server {
namespace fs = std::filesystem;
namespace sw = studies::sweep;
using engine::ConfigError;
using io::write_file_atomic;
using Json = io::Json;

namespace {

constexpr const char* kStatusFile = "status.json";
constexpr const char* kRequestFile = "request.json";
constexpr double kProgressInterval_s = 0.5;

void log_error(const std::string& what) { std::fprintf(stderr, "sweeps: %s\n", what.c_str()); }

// Every ConfigError of the spec names its field as `sweep run` does ("parameters[0].values");
// over REST the spec is one member of the body, so the field is prefixed with "spec.".
ConfigError in_spec(const ConfigError& e) {
  const std::string f = e.field();
  return ConfigError(f.rfind("spec", 0) == 0 ? f : "spec." + f, e.what());
}


}  // namespace

const char* to_string(SweepStatus s) {
  switch (s) {
    case SweepStatus::kQueued: return "queued";
    case SweepStatus::kRunning: return "running";
    case SweepStatus::kDone: return "done";
    case SweepStatus::kFailed: return "failed";
    case SweepStatus::kCancelled: return "cancelled";
  }
  return "?";
}

SweepStore::SweepStore(fs::path data_dir, std::string config_dir, int workers)
    : sweeps_dir_(data_dir / "sweeps"), config_dir_(std::move(config_dir)), workers_(workers) {
  if (workers < 0) throw std::invalid_argument("workers must be >= 0");
  std::error_code ec;
  fs::create_directories(sweeps_dir_, ec);
  if (ec) throw std::runtime_error("cannot create " + sweeps_dir_.string() + ": " + ec.message());
  load_existing();
  thread_ = std::thread([this] { sweep_main(); });
}

SweepStore::~SweepStore() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
    abort_run_ = true;
    listener_ = nullptr;
  }
  work_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SweepStore::set_listener(Listener f) {
  std::lock_guard lk(mu_);
  listener_ = std::move(f);
}

// What status.json holds, and what GET starts from.
Json SweepStore::status_fields(const Entry& e) {
  return {{"id", e.id},
          {"status", to_string(e.status)},
          {"name", e.spec ? Json(e.spec->name) : Json()},
          {"runs", e.spec ? Json(e.spec->runs) : Json()},
          {"created", e.created},
          {"started", e.started},
          {"finished", e.finished},
          {"error", e.error}};
}

void SweepStore::write_status(const Entry& e) const {
  write_file_atomic(e.dir / kStatusFile, status_fields(e).dump(2) + "\n");
}

void SweepStore::emit(const Entry& e) {
  Listener l;
  {
    std::lock_guard lk(mu_);
    l = listener_;
  }
  if (!l) return;
  const Json ev = {{"event", "sweep"},
                   {"id", e.id},
                   {"status", to_string(e.status)},
                   {"done", e.progress.done},
                   {"total", e.progress.total},
                   {"runs_per_s", e.progress.runs_per_s},
                   {"eta_s", e.progress.eta_s}};
  try {
    l(ev);
  } catch (const std::exception& ex) {
    log_error(std::string("listener: ") + ex.what());
  }
}

void SweepStore::load_existing() {
  std::error_code ec;
  std::vector<Entry> found;
  for (auto it = fs::directory_iterator(sweeps_dir_, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code e2;
    if (!looks_like_id(name, 's') || !it->is_directory(e2)) continue;
    Entry e;
    e.id = name;
    e.dir = it->path();
    const auto st = io::read_json_file(e.dir / kStatusFile);
    const Json created = st ? string_or_null(*st, "created") : Json();
    e.created = created.is_string() ? created.get<std::string>() : rfc3339({});
    e.started = st ? string_or_null(*st, "started") : Json();
    e.finished = st ? string_or_null(*st, "finished") : Json();
    e.error = st ? string_or_null(*st, "error") : Json();
    const Json status = st ? string_or_null(*st, "status") : Json();
    try {
      e.spec = std::make_shared<const sw::SweepSpec>(sw::load_plan(e.dir).spec);
    } catch (const std::exception& ex) {
      // Killed inside submit before plan.json was whole: nothing ran, nothing to resume.
      e.status = SweepStatus::kFailed;
      e.error = std::string("unreadable sweep folder: ") + ex.what();
      found.push_back(std::move(e));
      continue;
    }
    e.progress.total = e.spec->runs;
    if (status == "done" || status == "failed" || status == "cancelled") {
      e.status = status == "done"     ? SweepStatus::kDone
                 : status == "failed" ? SweepStatus::kFailed
                                      : SweepStatus::kCancelled;
      if (e.status == SweepStatus::kDone) e.progress.done = e.spec->runs;
    } else {
      // Queued or running when the server stopped: resumable, so it runs again.
      e.status = SweepStatus::kQueued;
      e.finished = nullptr;
    }
    found.push_back(std::move(e));
  }
  std::sort(found.begin(), found.end(), [](const Entry& a, const Entry& b) {
    return a.created != b.created ? a.created < b.created : a.id < b.id;
  });
  std::lock_guard lk(mu_);
  for (auto& e : found) {
    if (e.status == SweepStatus::kQueued) queue_.push_back(e.id);
    entries_.emplace(e.id, std::move(e));
  }
}

Json SweepStore::submit(const Json& body) {
  if (!body.is_object())
    throw ConfigError("body", "config error: the body must be an object {\"spec\": {...}, \"force\": false}");
  for (const auto& [k, v] : body.items())
    if (k != "spec" && k != "force")
      throw ConfigError(k, "config error: unknown key " + k + "; valid keys: spec, force");
  if (!body.contains("spec") || !body["spec"].is_object())
    throw ConfigError("spec", "config error: spec is required and must be an object (a sweep spec, config/sweeps/README.md)");
  bool force = false;
  if (body.contains("force")) {
    if (!body["force"].is_boolean())
      throw ConfigError("force", "config error: force must be true or false");
    force = body["force"].get<bool>();
  }
  const Json& spec_doc = body["spec"];
  std::shared_ptr<const sw::SweepSpec> spec;
  try {
    spec = std::make_shared<const sw::SweepSpec>(
        sw::parse_spec(spec_doc, {config_dir_, config_dir_, force, /*names_only=*/true}));
  } catch (const ConfigError& e) {
    throw in_spec(e);
  }

  Entry e;
  e.id = new_id('s');
  e.dir = sweeps_dir_ / e.id;
  e.spec = spec;
  e.created = now_rfc3339();
  e.progress.total = spec->runs;
  try {
    sw::prepare_dir(e.dir, sw::make_plan(*spec, 0, force));
    write_file_atomic(e.dir / kRequestFile, body.dump(2) + "\n");
    write_status(e);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(e.dir, ec);
    throw;
  }
  const Entry copy = e;
  {
    std::lock_guard lk(mu_);
    entries_.emplace(e.id, std::move(e));
  }
  emit(copy);  // queued, before the sweep thread can announce running
  {
    std::lock_guard lk(mu_);
    queue_.push_back(copy.id);
  }
  work_cv_.notify_one();
  return {{"id", copy.id}, {"status", "queued"}, {"runs", spec->runs}};
}

void SweepStore::sweep_main() {
  // The executor's threads are made by this one and inherit its nice value.
  lower_thread_priority(10);
  for (;;) {
    std::string id;
    {
      std::unique_lock lk(mu_);
      work_cv_.wait(lk, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      id = queue_.front();
      queue_.pop_front();
      busy_ = true;
      running_id_ = id;
      abort_run_ = false;
    }
    run_sweep(id);
    {
      std::lock_guard lk(mu_);
      busy_ = false;
      running_id_.clear();
    }
    idle_cv_.notify_all();
  }
}

void SweepStore::run_sweep(const std::string& id) {
  Entry e;
  {
    std::lock_guard lk(mu_);
    auto& ref = entries_.at(id);
    ref.status = SweepStatus::kRunning;
    ref.started = now_rfc3339();
    e = ref;
  }
  const sw::SweepSpec& spec = *e.spec;
  auto update = [&](const Entry& snapshot) {
    std::lock_guard lk(mu_);
    entries_.at(id) = snapshot;
  };
  try {
    write_status(e);
    emit(e);
    const fs::path results = e.dir / sw::kResultsFile;
    const uint64_t before = sw::read_results(results, spec).records.size();
    e.progress.done = before;
    sw::ExecuteOptions opt;
    opt.jobs = workers_;
    opt.progress_interval_s = kProgressInterval_s;
    opt.cancel = &abort_run_;
    opt.on_progress = [&](const sw::Progress& p) {
      e.progress.done = before + p.done;
      e.progress.elapsed_s = p.elapsed_s;
      e.progress.runs_per_s = p.elapsed_s > 0 ? p.done / p.elapsed_s : 0.0;
      e.progress.eta_s = e.progress.runs_per_s > 0
                             ? (p.total - p.done) / e.progress.runs_per_s
                             : 0.0;
      update(e);
      emit(e);
    };
    const sw::RunReport r =
        sw::run_into(spec, results, sw::all_indices(spec.runs), e.dir / sw::kTimeseriesDir, opt);
    // Stopped by the shutdown: it stays "running" on disk, and the next start resumes it.
    if (r.cancelled && stopping_) return;
    e.progress.done = r.records.size();
    e.progress.eta_s = 0.0;
    if (r.cancelled) {
      e.status = SweepStatus::kCancelled;  // by cancel(): the finished runs stay on disk
    } else if (r.failed > 0) {
      e.status = SweepStatus::kFailed;
      e.error = std::to_string(r.failed) + " runs failed (first: " + r.first_error + ")";
    } else {
      write_file_atomic(e.dir / sw::kSummaryFile, sw::summary_csv(spec, r.records));
      e.status = SweepStatus::kDone;
    }
  } catch (const std::exception& ex) {
    e.status = SweepStatus::kFailed;
    e.error = ex.what();
    log_error(e.id + ": " + ex.what());
  }
  e.finished = now_rfc3339();
  try {
    write_status(e);  // last: done on disk means results.jsonl and summary.csv are whole
  } catch (const std::exception& ex) {
    log_error(e.id + ": " + ex.what());
  }
  update(e);
  emit(e);
}

Json SweepStore::list() const {
  std::vector<const Entry*> v;
  std::lock_guard lk(mu_);
  for (const auto& [id, e] : entries_) v.push_back(&e);
  std::sort(v.begin(), v.end(), [](const Entry* a, const Entry* b) {
    return a->created != b->created ? a->created < b->created : a->id < b->id;
  });
  Json out = Json::array();
  for (const auto* e : v)
    out.push_back({{"id", e->id},
                   {"status", to_string(e->status)},
                   {"name", e->spec ? Json(e->spec->name) : Json()},
                   {"runs", e->spec ? Json(e->spec->runs) : Json()},
                   {"done", e->progress.done},
                   {"created", e->created},
                   {"finished", e->finished}});
  return {{"sweeps", out}};
}

std::optional<Json> SweepStore::get(const std::string& id) const {
  Entry e;
  {
    std::lock_guard lk(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return std::nullopt;
    e = it->second;
  }
  Json j = status_fields(e);
  j.update(Json{            {"progress",
             {{"done", e.progress.done},
              {"total", e.progress.total},
              {"elapsed_s", e.progress.elapsed_s},
              {"runs_per_s", e.progress.runs_per_s},
              {"eta_s", e.progress.eta_s}}},
            {"spec", e.spec ? e.spec->source : Json()},
            {"summary", nullptr}});
  const bool final = e.status != SweepStatus::kQueued && e.status != SweepStatus::kRunning;
  if (final) {
    // A finished sweep's results no longer change: its summary is computed once.
    std::lock_guard lk(mu_);
    if (auto c = summary_cache_.find(id); c != summary_cache_.end()) {
      j["summary"] = c->second;
      return j;
    }
  }
  if (e.spec) {
    // Read without the lock the running sweep holds: whole lines only, so a run being appended
    // right now is simply not there yet.
    const sw::ReadBack back = sw::read_results(e.dir / sw::kResultsFile, *e.spec);
    if (!back.records.empty()) {
      Json s = sw::summary_json(*e.spec, back.records);
      s["table"] = sw::summary_table(*e.spec, back.records);
      if (final) {
        std::lock_guard lk(mu_);
        summary_cache_[id] = s;
      }
      j["summary"] = std::move(s);
    }
  }
  return j;
}

SweepStore::CancelResult SweepStore::cancel(const std::string& id) {
  Entry snapshot;
  {
    std::lock_guard lk(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return CancelResult::kNotFound;
    Entry& e = it->second;
    if (e.status == SweepStatus::kRunning || running_id_ == id) {
      abort_run_ = true;  // the sweep thread records "cancelled" once its runs have stopped
      return CancelResult::kCancelling;
    }
    if (e.status != SweepStatus::kQueued) return CancelResult::kFinal;
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    e.status = SweepStatus::kCancelled;
    e.finished = now_rfc3339();
    snapshot = e;
  }
  write_status(snapshot);
  emit(snapshot);
  idle_cv_.notify_all();
  return CancelResult::kCancelled;
}

std::optional<fs::path> SweepStore::summary_csv_path(const std::string& id) const {
  std::lock_guard lk(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end() || it->second.status != SweepStatus::kDone) return std::nullopt;
  return it->second.dir / sw::kSummaryFile;
}

bool SweepStore::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock lk(mu_);
  return idle_cv_.wait_for(lk, timeout, [&] { return queue_.empty() && !busy_; });
}

}  // namespace auvtune::server
