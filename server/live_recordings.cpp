#include "live_recordings.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/foxglove/channels.hpp"
#include "store_ids.hpp"

namespace auvtune::server {
namespace fs = std::filesystem;
namespace fg = io::foxglove;
using Json = io::Json;

namespace {

constexpr const char* kFolder = "recordings";
constexpr const char* kPartial = ".partial.mcap";

// A file's modification time, RFC 3339 (what a recovered recording has for its end).
std::string file_time(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return "";
  return rfc3339(std::chrono::system_clock::from_time_t(st.st_mtim.tv_sec) +
                 std::chrono::microseconds(st.st_mtim.tv_nsec / 1000));
}

std::uintmax_t size_of(const fs::path& p) {
  std::error_code ec;
  const auto n = fs::file_size(p, ec);
  return ec ? 0 : n;
}

void log_error(const std::string& what) {
  std::fprintf(stderr, "auvtune: recording: %s\n", what.c_str());
}

}  // namespace

LiveRecordings::LiveRecordings(fs::path data_dir, ConfigSource config)
    : dir_(std::move(data_dir) / kFolder), config_(std::move(config)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("cannot create " + dir_.string() + ": " + ec.message());
  // What is there: finished files, and the temporary a crash left (".ID.mcap.tmp-XXXXXX"),
  // which becomes ID.partial.mcap.
  std::vector<std::pair<std::string, Entry>> found;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    Entry e;
    if (name.size() > 1 && name[0] == '.' && name.find(".mcap.tmp-") != std::string::npos) {
      const std::string id = name.substr(1, name.find(".mcap.tmp-") - 1);
      if (!looks_like_id(id, 'r')) continue;
      e.file = dir_ / (id + kPartial);
      std::error_code rn;
      fs::rename(it->path(), e.file, rn);
      if (rn) {
        log_error("cannot rename " + it->path().string() + ": " + rn.message());
        continue;
      }
      e.id = id;
      e.status = "interrupted";
    } else if (name.size() > std::strlen(kPartial) && name.ends_with(kPartial)) {
      e.id = name.substr(0, name.size() - std::strlen(kPartial));
      e.file = it->path();
      e.status = "interrupted";
    } else if (name.ends_with(".mcap")) {
      e.id = name.substr(0, name.size() - 5);
      e.file = it->path();
      e.status = "done";
    } else {
      continue;
    }
    if (!looks_like_id(e.id, 'r')) continue;
    e.finished = file_time(e.file);
    found.emplace_back(e.finished, std::move(e));
  }
  if (!found.empty()) io::fsync_directory(dir_);
  std::sort(found.begin(), found.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [t, e] : found) {
    e.seq = seq_++;
    entries_[e.id] = std::move(e);
  }
}

LiveRecordings::~LiveRecordings() {
  try {
    std::lock_guard lk(mu_);
    if (active_) {
      finish(*active_);
      active_.reset();
    }
  } catch (const std::exception& e) {
    log_error(std::string("at shutdown: ") + e.what());
  }
}

void LiveRecordings::finish(Active& a) {
  // The running segment's live metrics as the last batch had them, then the file.
  if (a.segment >= 0 && a.metrics.is_object()) {
    Json m = a.metrics;
    m["controller"] = a.adaptive ? "adaptive" : "pid";
    a.rec->add_metrics(m.dump());
  }
  a.rec->finish();
}

Json LiveRecordings::start(const Json& body) {
  io::RecordingOptions o;
  o.live = true;
  if (!body.is_null()) {
    if (!body.is_object())
      throw engine::ConfigError("",
                                "config error: the recording request is not a JSON object; valid: "
                                "{\"compression\": \"zstd\"|\"none\"}");
    for (auto it = body.begin(); it != body.end(); ++it)
      if (it.key() != "compression")
        throw engine::ConfigError(it.key(),
                                  "config error: unknown key " + it.key() + "; valid: compression");
    if (body.contains("compression")) {
      const Json& c = body["compression"];
      const auto parsed =
          c.is_string() ? io::mcap::parse_compression(c.get<std::string>()) : std::nullopt;
      if (!parsed)
        throw engine::ConfigError("compression", "config error: compression = " + c.dump() +
                                                     " is not known; valid: zstd, none");
      o.compression = *parsed;
    }
  }
  static const std::string mesh = io::default_vehicle_mesh();
  o.mesh_obj = mesh;
  {
    std::lock_guard lk(mu_);
    if (active_) throw Conflict("recording " + active_->id + " is under way; stop it first");
  }
  // Opened without the lock (it writes the metadata and the mesh); a second start meanwhile is
  // refused when this one takes its place below.
  std::string id;
  do {
    id = new_id('r');
  } while ([&] {
    std::lock_guard lk(mu_);
    return entries_.count(id) > 0;
  }());
  auto rec = std::make_unique<io::RunRecording>(dir_ / (id + ".mcap"), config_(), o);
  Active a;
  a.id = id;
  a.started = now_rfc3339();
  a.rec = std::move(rec);
  std::lock_guard lk(mu_);
  if (active_) throw Conflict("recording " + active_->id + " is under way; stop it first");
  Entry e;
  e.id = id;
  e.status = "recording";
  e.started = a.started;
  e.file = dir_ / (id + ".mcap");
  e.seq = seq_++;
  entries_[id] = e;
  active_ = std::move(a);
  return {{"id", id},
          {"status", "recording"},
          {"started", e.started},
          {"compression", io::mcap::to_string(o.compression)}};
}

Json LiveRecordings::stop() {
  std::optional<Active> a;
  {
    std::lock_guard lk(mu_);
    if (!active_) throw Conflict("no recording is under way");
    a = std::move(active_);
    active_.reset();
  }
  // Finished without the lock, so that the I/O thread's batches never wait for the fsync.
  const std::string finished = now_rfc3339();
  try {
    finish(*a);
  } catch (...) {
    std::lock_guard lk(mu_);
    entries_.erase(a->id);
    throw;
  }
  const fs::path file = a->rec->path();
  const Json result = {
      {"id", a->id},          {"status", "done"},       {"started", a->started},
      {"finished", finished}, {"bytes", size_of(file)}, {"messages", a->rec->message_count()}};
  std::lock_guard lk(mu_);
  Entry& e = entries_[a->id];
  e.status = "done";
  e.finished = finished;
  return result;
}

Json LiveRecordings::list() const {
  std::vector<Entry> v;
  Json active = nullptr;
  {
    std::lock_guard lk(mu_);
    for (const auto& [id, e] : entries_) v.push_back(e);
    if (active_) active = active_->id;
  }
  std::sort(v.begin(), v.end(), [](const Entry& a, const Entry& b) { return a.seq < b.seq; });
  Json items = Json::array();
  for (const Entry& e : v) {
    items.push_back({{"id", e.id},
                     {"status", e.status},
                     {"bytes", e.status == "recording" ? Json(nullptr) : Json(size_of(e.file))},
                     {"started", e.started.empty() ? Json(nullptr) : Json(e.started)},
                     {"finished", e.finished.empty() ? Json(nullptr) : Json(e.finished)}});
  }
  return {{"recording", active}, {"recordings", std::move(items)}};
}

std::optional<fs::path> LiveRecordings::path(const std::string& id) const {
  std::lock_guard lk(mu_);
  const auto it = entries_.find(id);
  if (it == entries_.end() || it->second.status == "recording") return std::nullopt;
  std::error_code ec;
  if (!fs::is_regular_file(it->second.file, ec)) return std::nullopt;
  return it->second.file;
}

void LiveRecordings::on_batch(const StateBatch& b) {
  std::lock_guard lk(mu_);
  if (!active_ || b.samples.empty()) return;
  Active& a = *active_;
  const bool reset = a.last_t >= 0.0 && b.samples.front().t_s < a.last_t;
  const bool plant = a.columns != nullptr && b.columns.get() != a.columns;
  if (reset || plant) {
    try {
      a.rec->reconfigure(config_(), reset);
    } catch (const std::exception& e) {
      log_error(std::string("cannot read the live config: ") + e.what());
    }
  }
  a.columns = b.columns.get();
  // A segment ended: its metrics as the last batch had them.
  if (a.segment >= 0 && b.segment != a.segment && a.metrics.is_object()) {
    Json m = a.metrics;
    m["controller"] = a.adaptive ? "adaptive" : "pid";
    a.rec->add_metrics(m.dump());
  }
  for (size_t i = 0; i < b.samples.size(); ++i)
    a.rec->add_live(b.samples[i], b.adaptive,
                    i < b.theta_hat.size() ? b.theta_hat[i] : engine::Vec6::Zero().eval());
  a.last_t = b.samples.back().t_s;
  a.segment = b.segment;
  a.metrics = b.metrics;
  a.adaptive = b.adaptive;
}

void LiveRecordings::on_event(const Json& event) {
  const std::string name = event.value("event", "");
  // Contacts are in the samples; experiment, sweep and tune events are not the live run's.
  if (name.empty() || name == "contact_begin" || name == "contact_end" || name == "experiment" ||
      name == "sweep" || name == "tune")
    return;
  std::lock_guard lk(mu_);
  if (!active_) return;
  Json rest = event;
  rest.erase("type");
  rest.erase("event");
  const int level = name == "fault" ? static_cast<int>(fg::LogLevel::kError)
                                    : static_cast<int>(fg::LogLevel::kInfo);
  std::string text = name;
  if (!rest.empty()) text += " " + rest.dump(-1, ' ', false, Json::error_handler_t::replace);
  active_->rec->add_event(level, std::move(text));
}

}  // namespace auvtune::server
