// The live simulation: one thread owns the engine state and steps it at real time times a
// speed factor. Network handlers never touch it: they post commands, which the thread applies
// between steps, and read the snapshots it publishes.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "io/config_json.hpp"
#include "io/sample_columns.hpp"
#include "metrics.hpp"
#include "simulation.hpp"

namespace auvtune::server { using Clock = std::chrono::steady_clock; }

namespace auvtune::server {

using io::Json;

// Every sample since the previous batch, at the stream rate.
struct StateBatch {
  long seq = 0;
  std::vector<engine::ControlSample> samples;
  std::vector<engine::Vec6> theta_hat;  // per sample, adaptive controller only
  bool adaptive = false;
  int segment = 0;
  long stride_steps = 1;  // physics steps between the samples kept (on the run's time grid)
  double stride_s = 0.001;
  Json metrics;  // live metrics of the running segment
  // The columns of these samples: MODEL.md's and those of the plant's parts on when they ran.
  std::shared_ptr<const std::vector<io::SampleColumn>> columns;
};

// A refusal: HTTP status, machine code, message, and the field at fault (may be empty).
struct CommandError {
  int status = 422;
  std::string code = "invalid";
  std::string message;
  std::string field;
};

struct CommandResult {
  bool ok = true;
  Json body;          // on success: what the ack carries
  CommandError error; // on failure
};

struct Command {
  std::string type;  // set_controller, set_gains, set_setpoint, set_schedule, pause, ...
  Json body;         // the request document (validated on the simulation thread)
  std::string by;    // who asked, for the broadcast events
  // Called on the simulation thread once the command is applied or refused. Must not block:
  // post the result to wherever it is needed.
  std::function<void(CommandResult)> done;
};

// What the linear analysis of the live loop needs (GET /api/analysis), taken on the simulation
// thread between two steps, so that the config, the state and the setpoint belong together.
struct LoopSnapshot {
  engine::Config config;                // as running: live gains, controller, plant, schedule
  engine::Simulation::LoopState state;  // the loop's state after the last step
  engine::Vec3 setpoint_deg = engine::Vec3::Zero();  // the desired (roll, pitch, yaw) held now
  double speed_mps = 0.0;               // the desired surge speed now
  double t_s = 0.0;
  std::optional<std::string> fault;     // the run faulted: its state is not an operating point
};

struct LiveStatus {
  double t_s = 0.0;
  bool running = false;
  double speed = 1.0;  // 0 means "max"
  std::optional<std::string> fault;
  long missed_deadlines = 0;
  long steps = 0;
  double max_lag_s = 0.0;
  double handoff_us_max = 0.0, handoff_us_mean = 0.0;  // the simulation thread's publish cost
};

class LiveSim {
 public:
  struct Hooks {
    std::function<void(std::shared_ptr<const StateBatch>)> on_batch;
    std::function<void(Json event)> on_event;
  };

  // max_schedule_rows: the longest schedule set_schedule accepts (the flag --max-schedule-rows).
  LiveSim(engine::Config cfg, std::string config_dir, double stream_rate_hz, Hooks hooks,
          size_t max_schedule_rows = kDefaultMaxScheduleRows);
  ~LiveSim();

  void start();
  void stop();
  void post(Command c);

  // The loop's snapshot, taken between two steps after the commands posted before it (so it
  // sees a gain change already acknowledged). `done` is called on the simulation thread and
  // must not block: post the work elsewhere. Any thread.
  void read_loop(std::function<void(LoopSnapshot)> done);

  // Snapshots, safe from any thread.
  Json config_json() const;  // the resolved config now (live gains, controller, schedule)
  Json state_json() const;   // latest sample, live metrics, status
  // The live run's closed segments as the page lists them (a segment's metrics are final when a
  // batch carries another segment's; cleared by a reset), the newest kFinishedSegmentsKept, so
  // that a page loaded or reloaded later shows the segments that ran before it (hello's
  // `finished_segments`).
  Json finished_segments_json() const;
  static constexpr size_t kFinishedSegmentsKept = 12;
  LiveStatus status() const;
  double stream_rate_hz() const { return stream_rate_hz_; }  // asked for (--stream-rate)
  // What is sent at 1x: the control rate over a whole decimation, which is below the rate asked
  // for when that does not divide the control rate, and the control rate when it asks for more.
  double streamed_rate_hz() const { return streamed_rate_hz_.load(); }

  // Names of the scenarios under config_dir/scenarios (the only ones `reset` accepts).
  std::vector<std::string> scenario_names() const;
  // The state batch's columns now (they change with the plant: PUT /api/plant). Any thread.
  std::shared_ptr<const std::vector<io::SampleColumn>> columns() const;

  static constexpr size_t kDefaultMaxScheduleRows = 1000;
  static constexpr double kBatchPeriod_s = 0.02;  // about 50 batches a second
  static constexpr double kMaxSpeed = 100.0, kMinSpeed = 0.1;
  // Faster than real time the stream thins out to at most this many times the stream rate in
  // samples per wall-clock second, so "max" cannot bury the I/O thread in JSON.
  static constexpr double kMaxStreamFactor = 10.0;

 private:
  void run();
  void apply(Command& c);
  CommandResult apply_checked(Command& c);
  // The commands (PROTOCOL.md "Commands"), one member each; each either applies whole or
  // throws a refusal and changes nothing. `r.body` is what the ack carries besides "ok" and "t".
  using CommandHandler = void (LiveSim::*)(const Command& c, CommandResult& r);
  static const std::map<std::string, CommandHandler>& command_handlers();
  void on_set_controller(const Command& c, CommandResult& r);
  void on_set_gains(const Command& c, CommandResult& r);
  void on_set_parameters(const Command& c, CommandResult& r);
  void on_set_plant(const Command& c, CommandResult& r);
  void on_set_setpoint(const Command& c, CommandResult& r);
  void on_set_schedule(const Command& c, CommandResult& r);
  void on_pause(const Command& c, CommandResult& r);
  void on_resume(const Command& c, CommandResult& r);
  void on_step(const Command& c, CommandResult& r);
  void on_reset(const Command& c, CommandResult& r);
  void on_set_speed(const Command& c, CommandResult& r);
  void on_ping(const Command& c, CommandResult& r);
  // An event named `name` by the command's sender, with `extra` fields.
  void event(const Command& c, const char* name, Json extra = Json::object());
  void rebuild(engine::Config cfg);
  void publish(bool force);
  void emit(Json event);
  void anchor_clock();
  // The status and, when `config_changed`, the config snapshot: the config (with the live
  // schedule) is serialised only when a command or a reset changed it, never per batch.
  void update_snapshots_locked(bool config_changed);
  void step_once();
  // The scenario's duration is over (issue 16): hold, pause or loop as scenario.end says.
  void end_of_scenario();

  // Immutable after construction.
  const std::string config_dir_;
  const double stream_rate_hz_;
  Hooks hooks_;
  const size_t max_schedule_rows_;
  std::atomic<double> streamed_rate_hz_{0.0};  // set by rebuild, read by any thread

  // Owned by the simulation thread.
  engine::Config base_cfg_;  // the config resets go back to (live gains kept)
  std::unique_ptr<engine::Simulation> sim_;
  std::unique_ptr<engine::MetricsRecorder> metrics_;
  int decimation_ = 1;      // control samples per streamed sample at 1x (stream rate)
  long thinning_ = 1;       // extra factor above kMaxStreamFactor x the stream rate
  long raw_since_publish_ = 0;
  Clock::time_point last_publish_;
  std::shared_ptr<StateBatch> pending_;
  long batch_seq_ = 0;
  bool running_ = true;
  double speed_ = 1.0;  // 0 = max
  std::chrono::steady_clock::time_point anchor_wall_;
  long anchor_step_ = 0;
  std::chrono::steady_clock::time_point next_publish_;
  long pending_steps_ = 0;  // single steps requested while paused
  int last_segment_ = -1;
  bool last_contact_ = false;
  double schedule_start_s_ = 0.0;                  // sim time the live schedule counts from
  std::vector<engine::ScheduleRow> schedule_rows_; // its rows, times relative to that
  // The step at which the scenario's own schedule ends (its duration), or -1 once a setpoint,
  // a schedule or the end itself replaced it: a schedule a client sets has no end.
  long end_step_ = -1;
  long missed_deadlines_ = 0;
  double max_lag_s_ = 0.0;
  double handoff_us_max_ = 0.0, handoff_us_sum_ = 0.0;
  long handoffs_ = 0;

  // Shared with other threads.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Command> queue_;
  std::deque<std::function<void(LoopSnapshot)>> loop_reads_;  // read_loop's, served in run()
  bool stopping_ = false;
  Json config_snapshot_;
  Json state_snapshot_;
  Json finished_segments_ = Json::array();  // guarded by mutex_
  Json last_batch_metrics_;                 // the previous batch's, guarded by mutex_
  std::shared_ptr<const std::vector<io::SampleColumn>> columns_;
  LiveStatus status_snapshot_;
  std::thread thread_;
};

Json sample_json(const engine::ControlSample& s, const std::vector<io::SampleColumn>& columns);

}  // namespace auvtune::server
