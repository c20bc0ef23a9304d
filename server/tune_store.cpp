#include "tune_store.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/json_text.hpp"
#include "store_ids.hpp"
#include "studies/line_log.hpp"
#include "studies/sweep/executor.hpp"
#include "studies/tune/tuner.hpp"

namespace auvtune::server {
namespace fs = std::filesystem;
namespace tn = studies::tune;
using engine::ConfigError;
using io::write_file_atomic;
using Json = io::Json;

namespace {

constexpr const char* kStatusFile = "status.json";
constexpr const char* kRequestFile = "request.json";
constexpr double kProgressInterval_s = 0.5;

void log_error(const std::string& what) { std::fprintf(stderr, "tunes: %s\n", what.c_str()); }

// The spec's ConfigErrors name their field as `auvtune tune` does ("parameters[0].min"); over
// REST the spec is one member of the body, so the field is prefixed with "spec.".
ConfigError in_spec(const ConfigError& e) {
  const std::string f = e.field();
  return ConfigError(f.empty() ? "spec" : "spec." + f, e.what());
}

tn::TuneSpec parse(const Json& spec_doc, const std::string& config_dir) {
  return tn::parse_tune_spec(spec_doc, {config_dir, config_dir, /*names_only=*/true});
}

Json opt_json(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

// pareto.csv as {"columns": [...], "rows": [[numbers or null]]}: the front for a client's plot.
Json csv_columns(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  Json out = {{"columns", Json::array()}, {"rows", Json::array()}};
  auto cells = [](const std::string& l) {
    std::vector<std::string> c;
    std::string cur;
    for (char ch : l) {
      if (ch == ',')
        c.push_back(cur), cur.clear();
      else
        cur += ch;
    }
    c.push_back(cur);
    return c;
  };
  if (!std::getline(in, line)) return out;
  for (const auto& c : cells(line)) out["columns"].push_back(c);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    Json row = Json::array();
    for (const auto& c : cells(line)) {
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      row.push_back(!c.empty() && end && *end == '\0' ? Json(v) : Json(nullptr));
    }
    out["rows"].push_back(std::move(row));
  }
  return out;
}

}  // namespace

const char* to_string(TuneStatus s) {
  switch (s) {
    case TuneStatus::kQueued:
      return "queued";
    case TuneStatus::kRunning:
      return "running";
    case TuneStatus::kDone:
      return "done";
    case TuneStatus::kFailed:
      return "failed";
    case TuneStatus::kCancelled:
      return "cancelled";
  }
  return "?";
}

TuneStore::TuneStore(fs::path data_dir, std::string config_dir, int jobs)
    : tunes_dir_(data_dir / "tunes"),
      config_dir_(std::move(config_dir)),
      jobs_(jobs > 0 ? jobs : std::max(1, studies::sweep::usable_cores() - 1)) {
  if (jobs < 0) throw std::invalid_argument("jobs must be >= 0");
  std::error_code ec;
  fs::create_directories(tunes_dir_, ec);
  if (ec) throw std::runtime_error("cannot create " + tunes_dir_.string() + ": " + ec.message());
  load_existing();
  thread_ = std::thread([this] { tune_main(); });
}

TuneStore::~TuneStore() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
    abort_run_ = true;
    listener_ = nullptr;
  }
  work_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void TuneStore::set_listener(Listener f) {
  std::lock_guard lk(mu_);
  listener_ = std::move(f);
}

// Evaluations over all tasks: a Pareto front spends the budget once per point.
uint64_t TuneStore::budget_of(const Entry& e) const {
  if (!e.spec) return 0;
  const auto& o = e.spec->optimizer;
  return e.spec->pareto ? o.budget * e.spec->pareto->points : o.budget;
}

Json TuneStore::status_fields(const Entry& e) const {
  return {{"id", e.id},
          {"status", to_string(e.status)},
          {"name", e.spec ? Json(e.spec->name) : Json()},
          {"controller", e.spec ? Json(e.spec->controller) : Json()},
          {"budget", e.spec ? Json(budget_of(e)) : Json()},
          {"created", e.created},
          {"started", e.started},
          {"finished", e.finished},
          {"error", e.error}};
}

void TuneStore::write_status(const Entry& e) const {
  write_file_atomic(e.dir / kStatusFile, status_fields(e).dump(2) + "\n");
}

void TuneStore::emit(const Entry& e) {
  Listener l;
  {
    std::lock_guard lk(mu_);
    l = listener_;
  }
  if (!l) return;
  const Json ev = {{"event", "tune"},
                   {"id", e.id},
                   {"status", to_string(e.status)},
                   {"done", e.progress.done},
                   {"total", e.progress.total},
                   {"best", opt_json(e.progress.best)},
                   {"evals_per_s", e.progress.evals_per_s},
                   {"eta_s", e.progress.eta_s}};
  try {
    l(ev);
  } catch (const std::exception& ex) {
    log_error(std::string("listener: ") + ex.what());
  }
}

void TuneStore::load_existing() {
  std::error_code ec;
  std::vector<Entry> found;
  for (auto it = fs::directory_iterator(tunes_dir_, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code e2;
    if (!looks_like_id(name, 't') || !it->is_directory(e2)) continue;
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
      const auto plan = io::read_json_file(e.dir / tn::kPlanFile);
      if (!plan || !plan->contains("spec"))
        throw std::runtime_error(std::string("no ") + tn::kPlanFile);
      e.spec = std::make_shared<const tn::TuneSpec>(parse((*plan)["spec"], config_dir_));
    } catch (const std::exception& ex) {
      // Killed inside submit before plan.json was whole (nothing ran), or a scenario it names is
      // gone from config/: nothing that can be resumed here.
      e.status = TuneStatus::kFailed;
      e.error = std::string("unreadable tune folder: ") + ex.what();
      found.push_back(std::move(e));
      continue;
    }
    e.progress.total = budget_of(e);
    if (status == "done" || status == "failed" || status == "cancelled") {
      e.status = status == "done"     ? TuneStatus::kDone
                 : status == "failed" ? TuneStatus::kFailed
                                      : TuneStatus::kCancelled;
    } else {
      // Queued or running when the server stopped: resumable, so it runs again.
      e.status = TuneStatus::kQueued;
      e.finished = nullptr;
    }
    // What the folder holds already, for the list and the first events.
    e.progress.done = studies::read_lines(e.dir / tn::kEvaluationsFile).lines.size();
    found.push_back(std::move(e));
  }
  std::sort(found.begin(), found.end(), [](const Entry& a, const Entry& b) {
    return a.created != b.created ? a.created < b.created : a.id < b.id;
  });
  std::lock_guard lk(mu_);
  for (auto& e : found) {
    if (e.status == TuneStatus::kQueued) queue_.push_back(e.id);
    entries_.emplace(e.id, std::move(e));
  }
}

Json TuneStore::submit(const Json& body) {
  if (!body.is_object())
    throw ConfigError("body", "config error: the body must be an object {\"spec\": {...}}");
  for (const auto& [k, v] : body.items())
    if (k != "spec") throw ConfigError(k, "config error: unknown key " + k + "; valid keys: spec");
  if (!body.contains("spec") || !body["spec"].is_object())
    throw ConfigError("spec",
                      "config error: spec is required and must be an object (a tune spec, "
                      "config/tunes/README.md)");
  std::shared_ptr<const tn::TuneSpec> spec;
  try {
    spec = std::make_shared<const tn::TuneSpec>(parse(body["spec"], config_dir_));
  } catch (const ConfigError& e) {
    throw in_spec(e);
  }

  Entry e;
  e.id = new_id('t');
  e.dir = tunes_dir_ / e.id;
  e.spec = spec;
  e.created = now_rfc3339();
  e.progress.total = budget_of(e);
  try {
    tn::prepare_dir(e.dir, tn::make_plan(*spec));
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
  emit(copy);  // queued, before the tune thread can announce running
  {
    std::lock_guard lk(mu_);
    queue_.push_back(copy.id);
  }
  work_cv_.notify_one();
  return {{"id", copy.id}, {"status", "queued"}, {"budget", budget_of(copy)}};
}

void TuneStore::tune_main() {
  // run_tune's pool and task threads are made by this thread and inherit its nice value (on
  // Linux the nice value is per thread), so the whole tune yields to the live simulation.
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
    run_one(id);
    {
      std::lock_guard lk(mu_);
      busy_ = false;
      running_id_.clear();
    }
    idle_cv_.notify_all();
  }
}

void TuneStore::run_one(const std::string& id) {
  Entry e;
  {
    std::lock_guard lk(mu_);
    auto& ref = entries_.at(id);
    ref.status = TuneStatus::kRunning;
    ref.started = now_rfc3339();
    e = ref;
  }
  const tn::TuneSpec& spec = *e.spec;
  auto update = [&](const Entry& snapshot) {
    std::lock_guard lk(mu_);
    entries_.at(id) = snapshot;
  };
  try {
    write_status(e);
    emit(e);
    // The folder's plan against today's config: a scenario edited since the submit would mix
    // evaluations of two problems, so that is refused (failed) rather than resumed.
    tn::prepare_dir(e.dir, tn::make_plan(spec));
    tn::TuneOptions opt;
    opt.jobs = jobs_;
    opt.progress_interval_s = kProgressInterval_s;
    opt.cancel = &abort_run_;
    opt.on_progress = [&](const tn::TuneProgress& p) {
      e.progress.done = p.done;
      e.progress.total = p.total;
      e.progress.reused = p.reused;
      e.progress.best = p.best;
      e.progress.elapsed_s = p.elapsed_s;
      const uint64_t fresh = p.done - p.reused;
      e.progress.evals_per_s = p.elapsed_s > 0 ? fresh / p.elapsed_s : 0.0;
      e.progress.eta_s = e.progress.evals_per_s > 0 && p.total > p.done
                             ? (p.total - p.done) / e.progress.evals_per_s
                             : 0.0;
      update(e);
      emit(e);
    };
    const tn::TuneResult r = tn::run_tune(spec, e.dir, opt);
    // Stopped by the shutdown: it stays "running" on disk, and the next start resumes it.
    if (r.cancelled && stopping_) return;
    e.progress.done = r.records.size();
    e.progress.reused = r.reused;
    e.progress.eta_s = 0.0;
    e.progress.best = r.best ? r.records[*r.best].e.objective : std::nullopt;
    e.status = r.cancelled ? TuneStatus::kCancelled : TuneStatus::kDone;
    if (!r.cancelled && !r.best)
      e.error = "no feasible candidate in " + std::to_string(r.records.size()) + " evaluations";
  } catch (const std::exception& ex) {
    e.status = TuneStatus::kFailed;
    e.error = ex.what();
    log_error(e.id + ": " + ex.what());
  }
  e.finished = now_rfc3339();
  try {
    write_status(e);  // last: done on disk means best.json and convergence.csv are whole
  } catch (const std::exception& ex) {
    log_error(e.id + ": " + ex.what());
  }
  update(e);
  emit(e);
}

Json TuneStore::list() const {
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
                   {"controller", e->spec ? Json(e->spec->controller) : Json()},
                   {"budget", e->spec ? Json(budget_of(*e)) : Json()},
                   {"done", e->progress.done},
                   {"best", opt_json(e->progress.best)},
                   {"created", e->created},
                   {"finished", e->finished}});
  return {{"tunes", out}};
}

// The evaluations in the folder, in convergence.csv's order, with best.json's best and start.
// Read without the tune thread's lock: whole lines only, so an evaluation being appended now is
// simply not there yet.
Json TuneStore::results_of(const Entry& e) const {
  const tn::TuneSpec& spec = *e.spec;
  const tn::TuneResult r = tn::read_tune_folder(spec, e.dir);
  Json best_doc = tn::best_json(spec, r);
  if (e.status == TuneStatus::kDone) {
    // The tuner's own file once it is written: the same, and what the CLI shows.
    if (auto f = io::read_json_file(e.dir / tn::kBestFile)) best_doc = *f;
  }
  Json conv = {{"n", Json::array()},
               {"task", Json::array()},
               {"objective", Json::array()},
               {"feasible", Json::array()},
               {"best_so_far", Json::array()}};
  std::optional<double> best;
  for (size_t i = 0; i < r.records.size(); ++i) {
    const tn::Evaluation& ev = r.records[i].e;
    if (ev.feasible && ev.objective && (!best || *ev.objective < *best)) best = ev.objective;
    conv["n"].push_back(i + 1);
    conv["task"].push_back(r.records[i].task);
    conv["objective"].push_back(opt_json(ev.objective));
    conv["feasible"].push_back(ev.feasible);
    conv["best_so_far"].push_back(opt_json(best));
  }
  Json best_out = nullptr;
  if (best_doc.value("feasible", false)) {
    best_out = best_doc;
    best_out.erase("start");
  }
  Json pareto = nullptr;
  if (spec.pareto && e.status == TuneStatus::kDone) {
    std::error_code ec;
    if (fs::exists(e.dir / tn::kParetoFile, ec))
      if (std::ifstream in(e.dir / tn::kParetoFile); in) {
        std::stringstream text;
        text << in.rdbuf();
        pareto = csv_columns(text.str());
      }
  }
  return {{"best", best_out},
          {"start", best_doc.contains("start") ? best_doc["start"] : Json(nullptr)},
          {"convergence", conv},
          {"pareto", pareto}};
}

std::optional<std::pair<fs::path, TuneStatus>> TuneStore::folder_of(const std::string& id) const {
  std::lock_guard lk(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return std::nullopt;
  return std::make_pair(it->second.dir, it->second.status);
}

std::optional<Json> TuneStore::get(const std::string& id) const {
  Entry e;
  {
    std::lock_guard lk(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return std::nullopt;
    e = it->second;
  }
  Json j = status_fields(e);
  j["progress"] = {{"done", e.progress.done},
                   {"total", e.progress.total},
                   {"reused", e.progress.reused},
                   {"elapsed_s", e.progress.elapsed_s},
                   {"evals_per_s", e.progress.evals_per_s},
                   {"eta_s", e.progress.eta_s}};
  j["spec"] = e.spec ? e.spec->source : Json();
  j.update(
      Json{{"best", nullptr}, {"start", nullptr}, {"convergence", nullptr}, {"pareto", nullptr}});
  if (!e.spec) return j;
  const bool final = e.status != TuneStatus::kQueued && e.status != TuneStatus::kRunning;
  if (final) {
    // An ended tune's folder no longer changes: its results are read once.
    std::lock_guard lk(mu_);
    if (auto c = results_cache_.find(id); c != results_cache_.end()) {
      j.update(c->second);
      return j;
    }
  }
  Json res = results_of(e);
  if (final) {
    std::lock_guard lk(mu_);
    results_cache_[id] = res;
  }
  j.update(res);
  return j;
}

TuneStore::CancelResult TuneStore::cancel(const std::string& id) {
  Entry snapshot;
  {
    std::lock_guard lk(mu_);
    auto it = entries_.find(id);
    if (it == entries_.end()) return CancelResult::kNotFound;
    Entry& e = it->second;
    if (e.status == TuneStatus::kRunning || running_id_ == id) {
      abort_run_ = true;  // the tune thread records "cancelled" once its evaluation has stopped
      return CancelResult::kCancelling;
    }
    if (e.status != TuneStatus::kQueued) return CancelResult::kFinal;
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    e.status = TuneStatus::kCancelled;
    e.finished = now_rfc3339();
    snapshot = e;
  }
  write_status(snapshot);
  emit(snapshot);
  idle_cv_.notify_all();
  return CancelResult::kCancelled;
}

bool TuneStore::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock lk(mu_);
  return idle_cv_.wait_for(lk, timeout, [&] { return queue_.empty() && !busy_; });
}

}  // namespace auvtune::server
