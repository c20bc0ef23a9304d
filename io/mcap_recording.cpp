#include "io/mcap_recording.hpp"

#include <pthread.h>

#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "version.hpp"

#include "io/config_json.hpp"
#include "io/data_dirs.hpp"
#include "io/foxglove/channels.hpp"
#include "io/results_json.hpp"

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
        writer(path, [&] {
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

  void write(fg::Channel c, std::uint64_t t_ns, std::string_view data) {
    const std::uint16_t id = channel[static_cast<int>(c)];
    if (id != 0) writer.write(id, t_ns, data);
  }
};

RunRecording::RunRecording(const fs::path& path, const Config& cfg, RecordingOptions o)
    : st_(std::make_unique<State>(path, cfg, o)), threaded_(o.threaded) {
  State& s = *st_;
  s.writer.add_metadata(
      "auvtune", {{"engine_version", engine::engine_version()},
                  {"scenario", cfg.scenario.name},
                  {"controller", engine::to_string(cfg.controller)},
                  {"time", "simulated: log time = publish time = simulated time in ns from the "
                           "run's start"},
                  {"config", to_json(cfg).dump()}});
  for (fg::Channel c : fg::channels_of(cfg)) {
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
  for (const Item& it : batch) {
    fg::SampleEncoder& e = s.encoder;
    e.encode(it.sample, it.telemetry);
    const std::uint64_t t = e.log_time_ns();
    s.last_ns = t;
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

void RunRecording::add(const ControlSample& s, const ControllerTelemetry& c) {
  if (failed_ && !threaded_) return;
  filling_.push_back({s, c});
  if (filling_.size() >= kBatch) hand_over();
}

void RunRecording::finish(const RunResult& r) {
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
  State& s = *st_;
  const ControllerKind controller = s.cfg.controller;
  for (const SegmentMetrics& m : r.metrics.segments)
    s.write(fg::Channel::kMetrics, fg::time_ns(m.t_end_s), fg::segment_metrics_message(m, controller));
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
