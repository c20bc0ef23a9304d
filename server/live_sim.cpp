#include "live_sim.hpp"

#include <pthread.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "batch_json.hpp"
#include "io/results_json.hpp"
#include "io/sample_columns.hpp"
#include "live_parameters.hpp"

namespace auvtune::server {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

CommandError refuse(int status, std::string code, std::string message, std::string field = "") {
  return {status, std::move(code), std::move(message), std::move(field)};
}

struct Refusal {
  CommandError error;
};

[[noreturn]] void fail(int status, const std::string& code, const std::string& message,
                       const std::string& field = "") {
  throw Refusal{refuse(status, code, message, field)};
}

// Commands are documents: anything the command does not read is a mistake worth naming.
void check_keys(const Json& body, std::initializer_list<const char*> allowed) {
  if (body.is_null()) return;
  if (!body.is_object()) fail(400, "malformed", "the request body must be a JSON object");
  for (auto it = body.begin(); it != body.end(); ++it) {
    if (std::find_if(allowed.begin(), allowed.end(),
                     [&](const char* k) { return it.key() == k; }) == allowed.end()) {
      std::string valid;
      for (const char* k : allowed) valid += (valid.empty() ? "" : ", ") + std::string(k);
      fail(422, "invalid",
           "unknown key " + it.key() + (valid.empty() ? "; this command takes no body"
                                                      : "; valid: " + valid),
           it.key());
    }
  }
}

engine::ControllerKind controller_from(const Json& body, const char* key) {
  if (!body.is_object() || !body.contains(key))
    fail(422, "invalid", std::string(key) + " is missing; valid: pid, adaptive", key);
  const Json& v = body[key];
  if (v == "pid") return engine::ControllerKind::kPid;
  if (v == "adaptive") return engine::ControllerKind::kAdaptive;
  fail(422, "invalid", std::string(key) + " = " + v.dump() + " is not a controller; valid: pid, adaptive",
       key);
}

}  // namespace

Json sample_json(const engine::ControlSample& s, const std::vector<io::SampleColumn>& columns) {
  Json j = Json::object();
  for (const auto& c : columns) {
    const double v = c.read(s);
    j[c.name] = c.integer ? Json(static_cast<long>(v)) : Json(v);
  }
  return j;
}

LiveSim::LiveSim(engine::Config cfg, std::string config_dir, double stream_rate_hz, Hooks hooks,
                 size_t max_schedule_rows)
    : config_dir_(std::move(config_dir)),
      stream_rate_hz_(stream_rate_hz),
      hooks_(std::move(hooks)),
      max_schedule_rows_(max_schedule_rows) {
  base_cfg_ = cfg;
  rebuild(std::move(cfg));
}

LiveSim::~LiveSim() { stop(); }

void LiveSim::start() { thread_ = std::thread([this] { run(); }); }

void LiveSim::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void LiveSim::post(Command c) {
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(c));
  }
  wake_.notify_one();
}

void LiveSim::read_loop(std::function<void(LoopSnapshot)> done) {
  {
    std::lock_guard lock(mutex_);
    loop_reads_.push_back(std::move(done));
  }
  wake_.notify_one();
}

std::vector<std::string> LiveSim::scenario_names() const {
  return io::scenario_names(config_dir_);
}

void LiveSim::rebuild(engine::Config cfg) {
  sim_ = std::make_unique<engine::Simulation>(cfg);
  sim_->set_unbounded();
  metrics_ = std::make_unique<engine::MetricsRecorder>(sim_->schedule(), cfg.scenario.duration_s,
                                                       cfg.control_period_s());
  decimation_ = std::max(1, static_cast<int>(std::lround(cfg.controllers.rate_hz / stream_rate_hz_)));
  streamed_rate_hz_ = cfg.controllers.rate_hz / decimation_;
  pending_ = std::make_shared<StateBatch>();
  thinning_ = 1;
  raw_since_publish_ = 0;
  last_publish_ = Clock::now();
  last_segment_ = -1;
  last_contact_ = false;
  schedule_start_s_ = 0.0;
  schedule_rows_ = cfg.scenario.schedule;
  {
    // A new run (the clock starts again): the page clears its list too.
    std::lock_guard lock(mutex_);
    finished_segments_ = Json::array();
    last_batch_metrics_ = Json();
  }
  end_step_ = std::lround(cfg.scenario.duration_s / cfg.physics.dt_s);
  anchor_clock();
  std::lock_guard lock(mutex_);
  columns_ = std::make_shared<const std::vector<io::SampleColumn>>(io::sample_columns(cfg.plant));
  update_snapshots_locked(true);
}

std::shared_ptr<const std::vector<io::SampleColumn>> LiveSim::columns() const {
  std::lock_guard lock(mutex_);
  return columns_;
}

void LiveSim::anchor_clock() {
  anchor_wall_ = Clock::now();
  anchor_step_ = sim_->steps_done();
}

Json LiveSim::config_json() const {
  std::lock_guard lock(mutex_);
  return config_snapshot_;
}

Json LiveSim::state_json() const {
  std::lock_guard lock(mutex_);
  return state_snapshot_;
}

Json LiveSim::finished_segments_json() const {
  std::lock_guard lock(mutex_);
  return finished_segments_;
}

LiveStatus LiveSim::status() const {
  std::lock_guard lock(mutex_);
  return status_snapshot_;
}

void LiveSim::update_snapshots_locked(bool config_changed) {
  if (config_changed) {
    const engine::Config& cfg = sim_->config();
    Json c = io::to_json(cfg);
    c["live"] = {{"schedule_start_s", schedule_start_s_},
                 {"schedule", io::to_json(schedule_rows_)},
                 {"smoothing", io::to_json(cfg.scenario.smoothing)}};
    config_snapshot_ = std::move(c);
  }
  status_snapshot_.t_s = sim_->time_s();
  status_snapshot_.running = running_;
  status_snapshot_.speed = speed_;
  status_snapshot_.fault = sim_->fault();
  status_snapshot_.missed_deadlines = missed_deadlines_;
  status_snapshot_.steps = sim_->steps_done();
  status_snapshot_.max_lag_s = max_lag_s_;
  status_snapshot_.handoff_us_max = handoff_us_max_;
  status_snapshot_.handoff_us_mean = handoffs_ ? handoff_us_sum_ / handoffs_ : 0.0;
}

void LiveSim::emit(Json event) {
  event["t"] = sim_->time_s();
  if (hooks_.on_event) hooks_.on_event(std::move(event));
}

void LiveSim::publish(bool force) {
  if (pending_->samples.empty() && !force) return;
  pending_->seq = ++batch_seq_;
  const long ratio = sim_->config().control_ratio();
  pending_->stride_steps = decimation_ * thinning_ * ratio;
  pending_->stride_s = pending_->stride_steps * sim_->config().physics.dt_s;
  // Thin the next batches if this one carried more than kMaxStreamFactor x the stream rate.
  const auto now = Clock::now();
  const double wall_s = std::max(1e-3, std::chrono::duration<double>(now - last_publish_).count());
  const double budget = kMaxStreamFactor * stream_rate_hz_ * wall_s;
  const double streamed = static_cast<double>(raw_since_publish_) / decimation_;
  thinning_ = std::max<long>(1, static_cast<long>(std::ceil(streamed / budget)));
  raw_since_publish_ = 0;
  last_publish_ = now;
  pending_->adaptive = sim_->config().controller == engine::ControllerKind::kAdaptive;
  pending_->segment = sim_->schedule().segment_at(sim_->time_s());
  pending_->metrics = io::to_json(metrics_->current());
  {
    std::lock_guard lock(mutex_);
    if (!pending_->samples.empty()) {
      Json st = sample_json(pending_->samples.back(), *pending_->columns);
      if (pending_->adaptive) {
        Json th = Json::array();
        for (int i = 0; i < 6; ++i) th.push_back(pending_->theta_hat.back()[i]);
        st["theta_hat"] = th;
      }
      state_snapshot_["sample"] = std::move(st);
    }
    state_snapshot_["metrics"] = pending_->metrics;
    // The page's rule for a closed segment, kept here for pages that connect later.
    const Json& m = pending_->metrics;
    if (last_batch_metrics_.is_object() && m.is_object() &&
        m.value("index", -1) != last_batch_metrics_.value("index", -1)) {
      finished_segments_.push_back(last_batch_metrics_);
      if (finished_segments_.size() > kFinishedSegmentsKept) finished_segments_.erase(finished_segments_.begin());
    }
    last_batch_metrics_ = m;
    update_snapshots_locked(false);
  }
  std::shared_ptr<const StateBatch> out = std::move(pending_);
  pending_ = std::make_shared<StateBatch>();
  const auto t0 = Clock::now();
  if (hooks_.on_batch) hooks_.on_batch(std::move(out));
  const double us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  handoff_us_max_ = std::max(handoff_us_max_, us);
  handoff_us_sum_ += us;
  ++handoffs_;
}

void LiveSim::run() {
  // Best effort: ask the scheduler to favour the thread that must keep real time (works as
  // root or with CAP_SYS_NICE; otherwise nothing changes).
  ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), -10);
  // Named so that `top -H`, gdb and the tests can tell it from the worker pools' threads.
  ::pthread_setname_np(::pthread_self(), "auvtune-live");
  next_publish_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(kBatchPeriod_s));
  const auto batch_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(kBatchPeriod_s));
  while (true) {
    std::deque<Command> commands;
    std::deque<std::function<void(LoopSnapshot)>> reads;
    {
      std::lock_guard lock(mutex_);
      if (stopping_) break;
      commands.swap(queue_);
      reads.swap(loop_reads_);
    }
    for (auto& c : commands) apply(c);
    // After the commands taken with them: a read posted after a gain change sees the new gains.
    // A copy of the config and the state (microseconds); the analysis runs elsewhere.
    if (!reads.empty()) {
      LoopSnapshot snap;
      snap.config = sim_->config();
      snap.state = sim_->loop_state();
      snap.t_s = sim_->time_s();
      snap.fault = sim_->fault();
      const engine::SetpointSample sp = sim_->schedule().at(snap.t_s);
      snap.setpoint_deg = sp.euler_d_rad * kRadToDeg;
      snap.speed_mps = sp.u_d_mps;
      for (auto& done : reads) done(snap);
    }

    const double dt = sim_->config().physics.dt_s;
    if (running_ && !sim_->fault()) {
      if (speed_ == 0.0) {
        // "max": as fast as the core allows, coming up for commands and batches every 2 ms.
        const auto until = Clock::now() + std::chrono::milliseconds(2);
        // (running_ too: the scenario's end may pause it mid-burst.)
        while (Clock::now() < until && !sim_->fault() && running_)
          for (int i = 0; i < 256 && !sim_->fault() && running_; ++i) step_once();
      } else {
        const auto now = Clock::now();
        const double elapsed = std::chrono::duration<double>(now - anchor_wall_).count();
        const long due = anchor_step_ + static_cast<long>(std::floor(elapsed * speed_ / dt));
        // Lateness of the oldest step that is due (no drift: the target comes from the anchor,
        // never from a running sum of sleeps).
        const long behind = due - sim_->steps_done();
        if (behind > 0) {
          const double late_s = elapsed - (sim_->steps_done() + 1 - anchor_step_) * dt / speed_;
          max_lag_s_ = std::max(max_lag_s_, late_s);
          if (late_s > kBatchPeriod_s) ++missed_deadlines_;
          if (late_s > 1.0) {
            anchor_clock();  // a stall (debugger, suspend): resume from now, don't sprint
          } else {
            while (sim_->steps_done() < due && !sim_->fault() && running_) step_once();
          }
        }
      }
    }

    const auto now = Clock::now();
    if (now >= next_publish_) {
      publish(false);
      next_publish_ += batch_period;
      if (next_publish_ < now) next_publish_ = now + batch_period;
    }

    std::unique_lock lock(mutex_);
    if (!queue_.empty() || !loop_reads_.empty() || stopping_) continue;
    if (running_ && speed_ == 0.0 && !sim_->fault()) continue;
    auto wake_at = next_publish_;
    if (running_ && !sim_->fault()) {
      const double next_step_s =
          (sim_->steps_done() + 1 - anchor_step_) * dt / speed_;
      wake_at = std::min(wake_at, anchor_wall_ + std::chrono::duration_cast<Clock::duration>(
                                                     std::chrono::duration<double>(next_step_s)));
    }
    wake_.wait_until(lock, wake_at, [&] { return !queue_.empty() || !loop_reads_.empty() || stopping_; });
  }
}

void LiveSim::step_once() {
  const engine::ControlSample* s = sim_->step();
  if (sim_->fault()) {
    running_ = false;
    emit({{"type", "event"}, {"event", "fault"}, {"by", "simulation"}, {"fault", *sim_->fault()}});
    publish(true);
    return;
  }
  if (sim_->steps_done() == end_step_) {
    end_of_scenario();
    if (sim_->steps_done() == 0) return;  // looped: a new run, and `s` was the old one's
  }
  if (!s) return;
  metrics_->add(*s);
  if (s->setpoint.segment != last_segment_) {
    if (last_segment_ >= 0) {
      emit({{"type", "event"}, {"event", "segment"}, {"by", "schedule"},
            {"segment", s->setpoint.segment},
            {"target_deg", Json::array({s->setpoint.euler_d_rad.x() * kRadToDeg,
                                        s->setpoint.euler_d_rad.y() * kRadToDeg,
                                        s->setpoint.euler_d_rad.z() * kRadToDeg})}});
    }
    last_segment_ = s->setpoint.segment;
  }
  if (s->contact != last_contact_) {
    emit({{"type", "event"}, {"event", s->contact ? "contact_begin" : "contact_end"},
          {"by", "simulation"}});
    last_contact_ = s->contact;
  }
  ++raw_since_publish_;
  const long control_index = s->step / sim_->config().control_ratio();
  if (control_index % (decimation_ * thinning_) == 0) {
    if (!pending_->columns) {
      std::lock_guard lock(mutex_);
      pending_->columns = columns_;
    }
    pending_->samples.push_back(*s);
    pending_->theta_hat.push_back(sim_->controller().telemetry().theta_hat);
  }
}

void LiveSim::end_of_scenario() {
  end_step_ = -1;
  const engine::ScenarioEnd how = sim_->config().scenario.end;
  Json ev = {{"type", "event"}, {"event", "end"}, {"by", "schedule"}, {"t", sim_->time_s()},
             {"end", engine::to_string(how)}};
  if (how == engine::ScenarioEnd::kLoop) {
    emit(ev);
    publish(true);  // the old run's samples go out with its columns
    // The stream's thinning is kept: at "max" a run loops every few tens of ms, and starting
    // each one at full density would send batches of every sample.
    const long thinning = thinning_;
    const long raw = raw_since_publish_;
    const Clock::time_point last = last_publish_;
    rebuild(base_cfg_);
    thinning_ = thinning;
    raw_since_publish_ = raw;
    last_publish_ = last;
    emit({{"type", "event"}, {"event", "reset"}, {"by", "schedule"}, {"t", sim_->time_s()},
          {"scenario", base_cfg_.scenario.name}, {"plant", io::to_json(sim_->config().plant)},
          {"columns", batch_columns_json(*columns())}});
    return;
  }
  // hold (and pause, which holds first so that a resume does not drive on into the wall): the
  // last row's attitude at zero surge speed, as a setpoint would set it.
  engine::ScheduleRow row = schedule_rows_.back();
  row.t_s = 0.0;
  row.u_mps = 0.0;
  sim_->replace_schedule({row}, sim_->config().scenario.smoothing);
  schedule_start_s_ = sim_->time_s();
  schedule_rows_ = {row};
  metrics_ = std::make_unique<engine::MetricsRecorder>(sim_->schedule(), 1e9, sim_->config().control_period_s());
  last_segment_ = -1;
  ev["setpoint"] = io::to_json(std::vector<engine::ScheduleRow>{row})[0];
  if (how == engine::ScenarioEnd::kPause) running_ = false;
  emit(ev);
  std::lock_guard lock(mutex_);
  update_snapshots_locked(true);  // the live schedule in GET /api/config changed
}

void LiveSim::apply(Command& c) {
  CommandResult r = apply_checked(c);
  if (r.ok) r.body["t"] = sim_->time_s();
  {
    std::lock_guard lock(mutex_);
    update_snapshots_locked(r.ok);  // a refused command changed nothing
  }
  if (c.done) c.done(std::move(r));
}

void LiveSim::event(const Command& c, const char* name, Json extra) {
  Json e = {{"type", "event"}, {"event", name}, {"by", c.by}};
  for (auto it = extra.begin(); it != extra.end(); ++it) e[it.key()] = it.value();
  emit(std::move(e));
}

// One handler per command (STYLE.md 12): the name a client sends, and the member that applies it.
const std::map<std::string, LiveSim::CommandHandler>& LiveSim::command_handlers() {
  static const std::map<std::string, CommandHandler> handlers = {
      {"set_controller", &LiveSim::on_set_controller},
      {"set_gains", &LiveSim::on_set_gains},
      {"set_parameters", &LiveSim::on_set_parameters},
      {"set_plant", &LiveSim::on_set_plant},
      {"set_setpoint", &LiveSim::on_set_setpoint},
      {"set_schedule", &LiveSim::on_set_schedule},
      {"pause", &LiveSim::on_pause},
      {"resume", &LiveSim::on_resume},
      {"step", &LiveSim::on_step},
      {"reset", &LiveSim::on_reset},
      {"set_speed", &LiveSim::on_set_speed},
      {"ping", &LiveSim::on_ping},
  };
  return handlers;
}

void LiveSim::on_set_controller(const Command& c, CommandResult& /*r: an ack with no body of its own*/) {
  const Json& b = c.body;
    check_keys(b, {"controller"});
    const auto kind = controller_from(b, "controller");
    sim_->switch_controller(kind);
    base_cfg_.controller = kind;
    metrics_ = std::make_unique<engine::MetricsRecorder>(
        sim_->schedule(), sim_->config().scenario.duration_s, sim_->config().control_period_s());
    last_segment_ = -1;
    event(c, "controller", {{"controller", engine::to_string(kind)}});
}

void LiveSim::on_set_gains(const Command& c, CommandResult& r) {
  const Json& b = c.body;
    check_keys(b, {"controller", "gains"});
    const auto kind = controller_from(b, "controller");
    if (!b.contains("gains"))
      fail(422, "invalid", "gains is missing; valid: an object of this controller's gains", "gains");
    Json gains;
    if (kind == engine::ControllerKind::kPid) {
      const auto g = io::pid_gains_from_json(b["gains"], sim_->config().controllers.pid, "gains");
      sim_->set_pid_gains(g);
      base_cfg_.controllers.pid = g;
      gains = io::to_json(g);
    } else {
      const auto g = io::adaptive_gains_from_json(b["gains"], sim_->config().controllers.adaptive,
                                                          "gains");
      sim_->set_adaptive_gains(g);
      base_cfg_.controllers.adaptive = g;
      gains = io::to_json(g);
    }
    r.body["gains"] = gains;
    event(c, "gains", {{"controller", engine::to_string(kind)}, {"gains", gains}});
}

// Parameters by config path (live_parameters.hpp; the Foxglove endpoint's setParameters): every
// value is read and checked before anything changes, so one bad value refuses the whole set;
// then the gains, the controller and the setpoint are applied by their own handlers (the same
// readers as PUT /api/gains and PUT /api/setpoint), each with its event.
void LiveSim::on_set_parameters(const Command& c, CommandResult& r) {
  const Json& b = c.body;
  check_keys(b, {"parameters"});
  if (!b.is_object() || !b.contains("parameters"))
    fail(422, "invalid", "parameters is missing; valid: an object {NAME: VALUE}", "parameters");
  const ParameterPatch p = parameter_patch(b["parameters"]);
  if (!p.pid.empty())
    io::pid_gains_from_json(p.pid, sim_->config().controllers.pid, "controllers.pid");
  if (!p.adaptive.empty())
    io::adaptive_gains_from_json(p.adaptive, sim_->config().controllers.adaptive,
                                 "controllers.adaptive");
  if (!p.setpoint.empty()) {
    engine::ScheduleRow base = sim_->schedule().rows()[sim_->schedule().segment_at(sim_->time_s())];
    base.t_s = 0.0;
    io::schedule_row_from_json(p.setpoint, base, "setpoint");
  }
  CommandResult part;
  Json applied = Json::array();
  if (!p.pid.empty()) {
    on_set_gains({"set_gains", {{"controller", "pid"}, {"gains", p.pid}}, c.by, {}}, part);
    applied.push_back("controllers.pid");
  }
  if (!p.adaptive.empty()) {
    on_set_gains({"set_gains", {{"controller", "adaptive"}, {"gains", p.adaptive}}, c.by, {}},
                 part);
    applied.push_back("controllers.adaptive");
  }
  if (p.controller) {
    on_set_controller({"set_controller", {{"controller", *p.controller}}, c.by, {}}, part);
    applied.push_back("controllers.active");
  }
  if (!p.setpoint.empty()) {
    on_set_setpoint({"set_setpoint", p.setpoint, c.by, {}}, part);
    applied.push_back("setpoint");
  }
  r.body["applied"] = applied;
}

void LiveSim::on_set_plant(const Command& c, CommandResult& r) {
  const Json& b = c.body;
  check_keys(b, {"plant"});
  if (!b.contains("plant") || !b["plant"].is_object())
    fail(422, "invalid", "plant is missing; valid: an object of plant parts (hydrostatics, added_mass, "
                         "current, disturbance, sensors, actuators), each optional", "plant");
  const engine::PlantConfig p =
      io::plant_from_json(b["plant"], sim_->config().plant, sim_->config().vehicle, "plant");
  // The samples gathered so far go out with the columns they were made with.
  publish(false);
  sim_->set_plant(p);
  base_cfg_.plant = p;
  {
    std::lock_guard lock(mutex_);
    columns_ = std::make_shared<const std::vector<io::SampleColumn>>(io::sample_columns(p));
  }
  const Json plant = io::to_json(p);
  const Json cols = batch_columns_json(io::sample_columns(p));
  r.body["plant"] = plant;
  r.body["columns"] = cols;
  event(c, "plant", {{"plant", plant}, {"columns", cols}});
}

void LiveSim::on_set_setpoint(const Command& c, CommandResult& r) {
  const Json& b = c.body;
    check_keys(b, {"phi_deg", "theta_deg", "psi_deg", "u"});
    const int k = sim_->schedule().segment_at(sim_->time_s());
    engine::ScheduleRow base = sim_->schedule().rows()[k];
    base.t_s = 0.0;
    const engine::ScheduleRow row = io::schedule_row_from_json(b.is_null() ? Json::object() : b, base, "");
    sim_->replace_schedule({row}, sim_->config().scenario.smoothing);
    schedule_start_s_ = sim_->time_s();
    schedule_rows_ = {row};
    end_step_ = -1;
    metrics_ = std::make_unique<engine::MetricsRecorder>(
        sim_->schedule(), 1e9, sim_->config().control_period_s());
    last_segment_ = -1;
    const Json row_json = io::to_json(std::vector<engine::ScheduleRow>{row})[0];
    r.body["setpoint"] = row_json;
    event(c, "setpoint", {{"setpoint", row_json}});
}

void LiveSim::on_set_schedule(const Command& c, CommandResult& /*r: an ack with no body of its own*/) {
  const Json& b = c.body;
    check_keys(b, {"schedule", "smoothing"});
    if (!b.contains("schedule"))
      fail(422, "invalid", "schedule is missing; valid: a list of rows {t, u, phi_deg, theta_deg, psi_deg}",
           "schedule");
    // Counted before a row is read: the rows of a huge schedule are never built.
    if (b["schedule"].is_array() && b["schedule"].size() > max_schedule_rows_)
      fail(422, "invalid",
           "schedule has " + std::to_string(b["schedule"].size()) + " rows; valid: 1 to " +
               std::to_string(max_schedule_rows_) + " rows (this server's --max-schedule-rows)",
           "schedule");
    auto rows = io::schedule_from_json(b["schedule"], "schedule");
    const auto smoothing = b.contains("smoothing")
                               ? io::smoothing_from_json(b["smoothing"], sim_->config().scenario.smoothing,
                                                                 "smoothing")
                               : sim_->config().scenario.smoothing;
    io::validate_schedule(rows, smoothing, std::numeric_limits<double>::infinity(), "schedule");
    sim_->replace_schedule(rows, smoothing);
    schedule_start_s_ = sim_->time_s();
    schedule_rows_ = rows;
    end_step_ = -1;
    metrics_ = std::make_unique<engine::MetricsRecorder>(
        sim_->schedule(), schedule_start_s_ + rows.back().t_s + 1e9, sim_->config().control_period_s());
    last_segment_ = -1;
    event(c, "schedule", {{"schedule", io::to_json(rows)},
                       {"smoothing", io::to_json(smoothing)},
                       {"start_s", schedule_start_s_}});
}

void LiveSim::on_pause(const Command& c, CommandResult& /*r: an ack with no body of its own*/) {
  const Json& b = c.body;
    check_keys(b, {});
    running_ = false;
    event(c, "paused");
}

void LiveSim::on_resume(const Command& c, CommandResult& /*r: an ack with no body of its own*/) {
  const Json& b = c.body;
    check_keys(b, {});
    if (sim_->fault())
      fail(409, "conflict", "the run faulted (" + *sim_->fault() + "); reset clears it");
    running_ = true;
    anchor_clock();
    event(c, "resumed");
}

void LiveSim::on_step(const Command& c, CommandResult& r) {
  const Json& b = c.body;
    check_keys(b, {"steps"});
    if (running_) fail(409, "conflict", "step works while paused; pause first");
    if (sim_->fault()) fail(409, "conflict", "the run faulted; reset clears it");
    long n = 1;
    if (b.is_object() && b.contains("steps")) {
      const Json& v = b["steps"];
      if (!v.is_number_integer() || v.get<long>() < 1 || v.get<long>() > 100000)
        fail(422, "invalid", "steps = " + v.dump() + " is out of range; valid: whole number in [1, 100000]",
             "steps");
      n = v.get<long>();
    }
    const long physics_steps = n * sim_->config().control_ratio();
    for (long i = 0; i < physics_steps && !sim_->fault(); ++i) step_once();
    publish(true);
    anchor_clock();
    r.body["steps"] = n;
}

void LiveSim::on_reset(const Command& c, CommandResult& /*r: an ack with no body of its own*/) {
  const Json& b = c.body;
    check_keys(b, {"scenario", "end"});
    // What the live run does at the scenario's end, from now on (the page's choice); read first
    // so that a bad value refuses the whole reset.
    std::optional<engine::ScenarioEnd> end;
    if (b.is_object() && b.contains("end")) {
      const Json& e = b["end"];
      if (e != "hold" && e != "pause" && e != "loop")
        fail(422, "invalid", "end = " + e.dump() + " is not an end; valid: hold, pause, loop", "end");
      end = e == "hold" ? engine::ScenarioEnd::kHold
            : e == "pause" ? engine::ScenarioEnd::kPause : engine::ScenarioEnd::kLoop;
    }
    engine::Config cfg = base_cfg_;
    std::string name = cfg.scenario.name;
    if (b.is_object() && b.contains("scenario")) {
      const auto names = scenario_names();
      const Json& v = b["scenario"];
      if (!v.is_string() || std::find(names.begin(), names.end(), v.get<std::string>()) == names.end()) {
        std::string valid;
        for (const auto& n : names) valid += (valid.empty() ? "" : ", ") + n;
        fail(422, "invalid", "scenario = " + v.dump() + " is not a scenario; valid: " + valid, "scenario");
      }
      name = v.get<std::string>();
      // Only names found in config/scenarios reach the loader: no path comes from a client.
      cfg = io::load_config({config_dir_, name, {}});
      cfg.controller = base_cfg_.controller;
      cfg.controllers = base_cfg_.controllers;  // live gains survive a reset
      io::validate(cfg);
      base_cfg_ = cfg;
    }
    if (end) cfg.scenario.end = base_cfg_.scenario.end = *end;
    rebuild(cfg);
    publish(true);
    // The scenario's plant may differ: the event carries it and the stream's columns from now.
    event(c, "reset", {{"scenario", name},
                       {"plant", io::to_json(sim_->config().plant)},
                       {"columns", batch_columns_json(*columns())}});
}

void LiveSim::on_set_speed(const Command& c, CommandResult& /*r: an ack with no body of its own*/) {
  const Json& b = c.body;
    check_keys(b, {"speed"});
    const Json v = b.is_object() && b.contains("speed") ? b["speed"] : Json();
    if (v == "max") {
      speed_ = 0.0;
    } else if (v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() >= kMinSpeed &&
               v.get<double>() <= kMaxSpeed) {
      speed_ = v.get<double>();
    } else {
      fail(422, "invalid", "speed = " + v.dump() + " is out of range; valid: [0.1, 100] or \"max\"", "speed");
    }
    anchor_clock();
    event(c, "speed", {{"speed", speed_ == 0.0 ? Json("max") : Json(speed_)}});
}

void LiveSim::on_ping(const Command& c, CommandResult& /*r: an ack with no body of its own*/) {
  const Json& b = c.body;
    check_keys(b, {});
}

CommandResult LiveSim::apply_checked(Command& c) {
  CommandResult r;
  try {
    const auto& handlers = command_handlers();
    const auto it = handlers.find(c.type);
    if (it == handlers.end()) {
      std::string valid;
      for (const auto& [name, h] : handlers) valid += (valid.empty() ? "" : ", ") + name;
      fail(400, "malformed", "unknown command " + c.type + "; valid: " + valid, "type");
    }
    (this->*it->second)(c, r);
  } catch (const Refusal& f) {
    r.ok = false;
    r.error = f.error;
  } catch (const engine::ConfigError& e) {
    r.ok = false;
    std::string msg = e.what();
    const std::string prefix = "config error: ";
    if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
    r.error = refuse(422, "invalid", msg, e.field());
  }
  return r;
}

}  // namespace auvtune::server
