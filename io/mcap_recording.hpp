// The MCAP recording of one run (issue 15): the channels of io/foxglove/channels.hpp written by
// io/mcap_writer.hpp, for `auvtune run --mcap`, an experiment's run.mcap, a sweep's run-I.mcap
// and the server's live recordings.
//
// What the file holds:
//   - metadata record "auvtune": engine_version (engine/version.hpp), config (the resolved
//     config, io::to_json, at the start), scenario, controller, mode ("run" or "live"), and
//     time = log time = publish time = the simulated time in ns;
//   - /scene once at the start; per recorded sample /auv/state, /auv/setpoint, two /tf, and
//     /auv/theta_hat (adaptive controller) or /auv/thrusters (thruster plant) where the run has
//     them; /auv/events at contact changes (seen at the recorded samples), for the fault of a
//     diverged run, and for what add_event() is given;
//   - /auv/metrics: a run's segments at finish(), each at its segment's end time; a live
//     recording's as add_metrics() gives them. The attachment metrics.json: a run's
//     io::to_json(RunMetrics), a live recording's segment messages as a JSON array.
//
// A run records the channels its config has (foxglove::channels_of). A live recording (live =
// true) has all eight from the start, since its controller and plant may change under it
// (reconfigure); its time runs on across a reset of the simulation (its samples' time going
// back): from then the log time is offset so that it never goes backwards, while the messages'
// own "t" stays the simulation's.
//
// The simulation loop only copies each sample into a batch (add): encoding, compression and the
// file are the work of a thread of the recording's own (unless threaded = false), so the run
// goes on while the previous batch is written. At most a few batches wait; past that add() waits
// for the writer.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "io/engine_types.hpp"
#include "io/mcap_writer.hpp"
#include "runner.hpp"

namespace auvtune::io {

struct RecordingOptions {
  mcap::Compression compression = mcap::Compression::kZstd;
  std::size_t chunk_size = 1 << 20;
  // The text of an OBJ file for the vehicle's model in /scene (default_vehicle_mesh()); empty:
  // the collision box alone.
  std::string mesh_obj;
  bool threaded = true;
  bool live = false;  // every channel from the start; time offset across resets
};

// assets/auv.obj (io/data_dirs.hpp), or empty when it cannot be found or read.
std::string default_vehicle_mesh();

class RunRecording {
 public:
  // Opens the file (a temporary beside `path`, mcap_writer.hpp) and writes the metadata, the
  // schemas, channels and /scene. Throws std::runtime_error if it cannot be created.
  RunRecording(const std::filesystem::path& path, const Config& cfg, RecordingOptions o = {});
  // Without finish(): the thread is stopped and the temporary file removed.
  ~RunRecording();
  RunRecording(const RunRecording&) = delete;
  RunRecording& operator=(const RunRecording&) = delete;

  // One recorded control sample and the controller's telemetry at it. Cheap: a copy. After a
  // write error it does nothing (finish() reports the error).
  void add(const ControlSample& s, const ControllerTelemetry& c);
  // A live sample: Theta-hat when the controller is adaptive (the stream carries no more).
  void add_live(const ControlSample& s, bool adaptive, const Vec6& theta_hat);
  // The controller or the plant changed (live): samples added after it are encoded for `cfg`;
  // with `scene`, /scene is published again for it (a reset may bring another tank).
  void reconfigure(const Config& cfg, bool scene = false);
  // A foxglove.Log on /auv/events, or a message on /auv/metrics, at the time of the last sample
  // added before it.
  void add_event(int level, std::string text);  // level: foxglove::LogLevel
  void add_metrics(std::string message);
  // Writes what is still queued, the segment metrics, the fault of a diverged run, the
  // attachment; closes and renames the file into place. Throws std::runtime_error (a write error
  // of the thread included); the temporary is removed then.
  void finish(const RunResult& r);
  // The same for a live recording (its metrics are those add_metrics() gave).
  void finish();

  const std::filesystem::path& path() const;
  const std::filesystem::path& temporary_path() const;
  std::uint64_t message_count() const;  // after finish()

 private:
  struct Item {
    enum Kind : std::uint8_t { kSample, kEvent, kMetrics, kConfig } kind = kSample;
    ControlSample sample;
    ControllerTelemetry telemetry;
    bool adaptive = false;
    bool scene = false;
    int level = 0;
    std::string text;
    std::shared_ptr<const Config> cfg;
  };
  struct State;  // the writer and the encoder, touched by one thread at a time
  void push(Item&& it);
  void process(std::vector<Item>& batch);
  void worker_main();
  void hand_over();
  void drain();

  std::unique_ptr<State> st_;
  bool threaded_;
  std::vector<Item> filling_;
  std::mutex mu_;
  std::condition_variable work_cv_, space_cv_;
  std::deque<std::vector<Item>> queue_;
  std::vector<std::vector<Item>> spare_;
  bool closing_ = false;
  bool failed_ = false;  // set by the thread; add() then drops samples
  std::exception_ptr error_;
  std::thread worker_;
  bool finished_ = false;
};

}  // namespace auvtune::io
