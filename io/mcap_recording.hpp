// The MCAP recording of one run (issue 15): the channels of io/foxglove/channels.hpp written by
// io/mcap_writer.hpp, for `auvtune run --mcap` and an experiment's run.mcap.
//
// What the file holds:
//   - metadata record "auvtune": engine_version (engine/version.hpp), config (the resolved
//     config, io::to_json), scenario, controller, and time = "simulated" (log time = publish
//     time = the simulated time in ns, from 0 at the run's start);
//   - /scene once at t = 0; per recorded sample /auv/state, /auv/setpoint, two /tf, and
//     /auv/theta_hat or /auv/thrusters where the run has them; /auv/events at contact changes
//     (seen at the recorded samples) and for the fault of a diverged run;
//   - at finish(), /auv/metrics: one message per segment of the run's metrics table, each at
//     its segment's end time; and the attachment metrics.json (io::to_json(RunMetrics)).
//
// The simulation loop only copies each sample into a batch (add): encoding, compression and the
// file are the work of a thread of the recording's own (unless threaded = false), so the run
// goes on while the previous batch is written. At most a few batches wait; past that add() waits
// for the writer.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "runner.hpp"

#include "io/engine_types.hpp"
#include "io/mcap_writer.hpp"

namespace auvtune::io {

struct RecordingOptions {
  mcap::Compression compression = mcap::Compression::kZstd;
  std::size_t chunk_size = 1 << 20;
  // The text of an OBJ file for the vehicle's model in /scene (default_vehicle_mesh()); empty:
  // the collision box alone.
  std::string mesh_obj;
  bool threaded = true;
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
  // Writes what is still queued, the segment metrics, the fault of a diverged run, the
  // attachment; closes and renames the file into place. Throws std::runtime_error (a write error
  // of the thread included); the temporary is removed then.
  void finish(const RunResult& r);

 private:
  struct Item {
    ControlSample sample;
    ControllerTelemetry telemetry;
  };
  struct State;  // the writer and the encoder, touched by one thread at a time
  void process(std::vector<Item>& batch);
  void worker_main();
  void hand_over();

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
