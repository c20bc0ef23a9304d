#include "io/mcap_recording.hpp"

#include <pthread.h>

#include <array>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "io/config_json.hpp"
#include "io/data_dirs.hpp"
#include "io/foxglove/channels.hpp"
#include "io/results_json.hpp"
#include "version.hpp"

namespace auvtune::io {
namespace fs = std::filesystem;
namespace fg = foxglove;
namespace {

constexpr size_t kBatch = 256;     // samples handed to the thread at once
constexpr size_t kMaxQueued = 16;  // batches waiting before add() waits (~4 k samples)

}  // namespace

std::string default_vehicle_mesh() {
  try {
    std::ifstream f(data_dir(DataDir::kAssets) / "auv.obj", std::ios::binary);
    if (!f) return {};
    std::ostringstream ss;
    ss << f.rdbuf();
    return ss.str();
  } catch (const std::exception&) {
    return {};  // no assets folder: the box alone
  }
}

struct RunRecording::State {
  State(const fs::path& path, const Config& c, const RecordingOptions& o)
      : cfg(c),
        writer(path,
               [&] {
                 mcap::WriterOptions w;
                 w.compression = o.compression;
                 w.chunk_size = o.chunk_size;
                 w.library = std::string("auvtune ") + engine::engine_version();
                 return w;
               }()),
        encoder(c) {
    channel.fill(0);
  }
  Config cfg;
  mcap::Writer writer;
  fg::SampleEncoder encoder;
  std::array<std::uint16_t, fg::kChannelCount> channel;  // MCAP channel id per Channel, 0: none
  std::uint64_t last_ns = 0;
  bool any_sample = false;
  bool live = false;
  std::string mesh_obj;
  std::string live_metrics = "[";  // the attachment of a live recording

  void write(fg::Channel c, std::uint64_t t_ns, std::string_view data) {
    const std::uint16_t id = channel[static_cast<int>(c)];
    if (id != 0) writer.write(id, t_ns, data);
  }
};

RunRecording::RunRecording(const fs::path& path, const Config& cfg, RecordingOptions o)
    : st_(std::make_unique<State>(path, cfg, o)), threaded_(o.threaded) {
  State& s = *st_;
  s.live = o.live;
  if (o.live) s.mesh_obj = o.mesh_obj;  // for a /scene after a reset
  s.writer.add_metadata(
      "auvtune",
      {{"engine_version", engine::engine_version()},
       {"scenario", cfg.scenario.name},
       {"controller", engine::to_string(cfg.controller)},
       {"mode", o.live ? "live" : "run"},
       {"time", o.live ? "simulated: log time = publish time = simulated time in ns, offset "
                         "after a reset so that it never goes back"
                       : "simulated: log time = publish time = simulated time in ns from the "
                         "run's start"},
       {"config", to_json(cfg).dump()}});
  std::vector<fg::Channel> channels = fg::channels_of(cfg);
  if (o.live) {
    channels.clear();
    for (const fg::ChannelSpec& c : fg::channel_specs()) channels.push_back(c.id);
  }
  for (fg::Channel c : channels) {
    const fg::ChannelSpec& sp = fg::spec(c);
    const std::uint16_t schema =
        s.writer.add_schema(sp.schema_name, fg::kSchemaEncoding, fg::schema_text(c));
    s.channel[static_cast<int>(c)] = s.writer.add_channel(schema, sp.topic, fg::kMessageEncoding);
  }
  s.write(fg::Channel::kScene, 0, fg::scene_update_message(cfg, o.mesh_obj, 0.0));
  filling_.reserve(kBatch);
  if (threaded_)
    worker_ = std::thread([this] {
      ::pthread_setname_np(::pthread_self(), "auvtune-mcap");  // in top, perf and gdb
      worker_main();
    });
}

RunRecording::~RunRecording() {
  if (worker_.joinable()) {
    {
      std::lock_guard lk(mu_);
      closing_ = true;
      failed_ = true;  // abandon what is queued
    }
    work_cv_.notify_all();
    space_cv_.notify_all();
    worker_.join();
  }
  // st_'s writer removes the temporary file unless it was closed.
}

void RunRecording::process(std::vector<Item>& batch) {
  State& s = *st_;
  fg::SampleEncoder& e = s.encoder;
  for (Item& it : batch) {
    switch (it.kind) {
      case Item::kConfig:
        e.reconfigure(*it.cfg);
        if (it.scene)
          s.write(fg::Channel::kScene, s.last_ns,
                  fg::scene_update_message(*it.cfg, s.mesh_obj, s.last_ns * 1e-9));
        continue;
      case Item::kEvent:
        // (foxglove timestamps are the log time, as /tf's)
        s.write(fg::Channel::kEvents, s.last_ns,
                fg::log_message(static_cast<double>(s.last_ns) * 1e-9,
                                static_cast<fg::LogLevel>(it.level), it.text));
        continue;
      case Item::kMetrics:
        s.write(fg::Channel::kMetrics, s.last_ns, it.text);
        if (s.live_metrics.size() > 1) s.live_metrics += ',';
        s.live_metrics += it.text;
        continue;
      case Item::kSample:
        break;
    }
    if (s.live) {
      // A reset takes the simulation's time back: the log time runs on from where it was.
      e.set_adaptive(it.adaptive);
      const std::uint64_t t = fg::time_ns(it.sample.t_s);
      if (s.any_sample && t + e.time_offset_ns() <= s.last_ns)
        e.set_time_offset_ns(s.last_ns + 1000000 - t);  // a millisecond after the last sample
    }
    e.encode(it.sample, it.telemetry);
    const std::uint64_t t = e.log_time_ns();
    s.last_ns = t;
    s.any_sample = true;
    s.write(fg::Channel::kState, t, e.state());
    s.write(fg::Channel::kSetpoint, t, e.setpoint());
    s.write(fg::Channel::kTf, t, e.tf_body());
    s.write(fg::Channel::kTf, t, e.tf_desired());
    if (!e.theta_hat().empty()) s.write(fg::Channel::kThetaHat, t, e.theta_hat());
    if (!e.thrusters().empty()) s.write(fg::Channel::kThrusters, t, e.thrusters());
    for (const std::string& ev : e.events()) s.write(fg::Channel::kEvents, t, ev);
  }
  batch.clear();
}

void RunRecording::worker_main() {
  for (;;) {
    std::vector<Item> batch;
    {
      std::unique_lock lk(mu_);
      work_cv_.wait(lk, [&] { return closing_ || !queue_.empty(); });
      if (failed_ || queue_.empty()) return;  // (closing with nothing left, or abandoned)
      batch = std::move(queue_.front());
      queue_.pop_front();
    }
    space_cv_.notify_one();
    try {
      process(batch);
    } catch (...) {
      std::lock_guard lk(mu_);
      error_ = std::current_exception();
      failed_ = true;
      queue_.clear();
      space_cv_.notify_all();
      return;
    }
    std::lock_guard lk(mu_);
    if (spare_.size() < 2) spare_.push_back(std::move(batch));
  }
}

void RunRecording::hand_over() {
  if (filling_.empty()) return;
  if (!threaded_) {
    try {
      process(filling_);
    } catch (...) {
      error_ = std::current_exception();
      failed_ = true;
      filling_.clear();
    }
    return;
  }
  std::unique_lock lk(mu_);
  space_cv_.wait(lk, [&] { return failed_ || queue_.size() < kMaxQueued; });
  if (failed_) {
    filling_.clear();
    return;
  }
  queue_.push_back(std::move(filling_));
  if (!spare_.empty()) {
    filling_ = std::move(spare_.back());
    spare_.pop_back();
  } else {
    filling_ = {};
    filling_.reserve(kBatch);
  }
  lk.unlock();
  work_cv_.notify_one();
}

void RunRecording::push(Item&& it) {
  if (failed_ && !threaded_) return;
  const bool sample = it.kind == Item::kSample;
  filling_.push_back(std::move(it));
  // Events, metrics and changes are rare: handed over at once, so that they keep their place.
  if (filling_.size() >= kBatch || !sample) hand_over();
}

void RunRecording::add(const ControlSample& s, const ControllerTelemetry& c) {
  if (failed_ && !threaded_) return;
  filling_.emplace_back();
  filling_.back().sample = s;
  filling_.back().telemetry = c;
  if (filling_.size() >= kBatch) hand_over();
}

void RunRecording::add_live(const ControlSample& s, bool adaptive, const Vec6& theta_hat) {
  Item it;
  it.sample = s;
  it.adaptive = adaptive;
  it.telemetry.theta_hat = theta_hat;
  it.telemetry.restoring_hat_Nm = std::numeric_limits<double>::quiet_NaN();  // not streamed
  push(std::move(it));
}

void RunRecording::reconfigure(const Config& cfg, bool scene) {
  Item it;
  it.kind = Item::kConfig;
  it.scene = scene;
  it.cfg = std::make_shared<const Config>(cfg);
  push(std::move(it));
}

void RunRecording::add_event(int level, std::string text) {
  Item it;
  it.kind = Item::kEvent;
  it.level = level;
  it.text = std::move(text);
  push(std::move(it));
}

void RunRecording::add_metrics(std::string message) {
  Item it;
  it.kind = Item::kMetrics;
  it.text = std::move(message);
  push(std::move(it));
}

void RunRecording::drain() {
  if (finished_) throw std::logic_error("RunRecording::finish called twice");
  finished_ = true;
  hand_over();
  if (worker_.joinable()) {
    {
      std::lock_guard lk(mu_);
      closing_ = true;
    }
    work_cv_.notify_all();
    worker_.join();
  }
  if (error_) std::rethrow_exception(error_);
}

void RunRecording::finish() {
  drain();
  State& s = *st_;
  s.writer.add_attachment("metrics.json", "application/json", s.live_metrics + "]\n", s.last_ns);
  s.writer.close();
}

const fs::path& RunRecording::path() const { return st_->writer.path(); }
const fs::path& RunRecording::temporary_path() const { return st_->writer.temporary_path(); }
std::uint64_t RunRecording::message_count() const { return st_->writer.message_count(); }

void RunRecording::finish(const RunResult& r) {
  drain();
  State& s = *st_;
  const ControllerKind controller = s.cfg.controller;
  for (const SegmentMetrics& m : r.metrics.segments)
    s.write(fg::Channel::kMetrics, fg::time_ns(m.t_end_s),
            fg::segment_metrics_message(m, controller));
  if (r.fault) {
    const double t = r.steps * s.cfg.physics.dt_s;
    s.write(fg::Channel::kEvents, std::max(s.last_ns, fg::time_ns(t)),
            fg::log_message(t, fg::LogLevel::kError, "run stopped: " + *r.fault));
  }
  s.writer.add_attachment("metrics.json", "application/json", to_json(r.metrics).dump(2) + "\n",
                          s.last_ns);
  s.writer.close();
}

}  // namespace auvtune::io
