// Live recordings (issue 15; PROTOCOL.md "Recordings"): the live simulation recorded as MCAP
// (io/mcap_recording.hpp, live mode) between POST /api/recording/start and /stop, at the stream
// rate, under DATA/recordings/:
//   ID.mcap           a finished recording ("done")
//   .ID.mcap.tmp-*    the one under way; a crash leaves it, whole up to its last chunk, and the
//                     next start-up renames it ID.partial.mcap ("interrupted"), which streaming
//                     readers read (it has no summary)
// Ids are "r" + 12 random hex digits and only looked up in the in-memory index.
//
// What goes in besides the samples of the state batches: the live events (the fault, segment
// changes, every applied command with who sent it) on /auv/events, at the time of the last
// sample before them; a segment's live metrics on /auv/metrics when the next segment starts; the
// controller and plant as they change (a batch with other columns or controller), and /scene
// again after a reset. Contacts are seen in the samples, as in a run's recording.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

#include "io/mcap_recording.hpp"
#include "live_sim.hpp"

namespace auvtune::server {

class LiveRecordings {
 public:
  using Json = io::Json;
  using ConfigSource = std::function<engine::Config()>;  // the live config now

  // Creates data_dir/recordings/ if missing and indexes it (renaming what a crash left).
  // Throws std::runtime_error if the folder is unusable.
  LiveRecordings(std::filesystem::path data_dir, ConfigSource config);
  // A recording under way is finished, as by stop().
  ~LiveRecordings();
  LiveRecordings(const LiveRecordings&) = delete;
  LiveRecordings& operator=(const LiveRecordings&) = delete;

  struct Conflict : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  // body: null or {"compression": "zstd"|"none"}. Returns {"id", "status": "recording",
  // "started", "compression"}. Throws Conflict if one is under way, engine::ConfigError naming
  // the field for a bad body, std::runtime_error if the file cannot be created.
  Json start(const Json& body);
  // Finishes the one under way: {"id", "status": "done", "started", "finished", "bytes",
  // "messages"}. Throws Conflict if none is, std::runtime_error if writing failed (the
  // temporary is removed then).
  Json stop();
  // {"recording": ID or null, "recordings": [{"id", "status", "bytes", "started", "finished"}]}
  // in order of start (recovered ones by their file time).
  Json list() const;
  // The file of a recording that is not under way (done or interrupted).
  std::optional<std::filesystem::path> path(const std::string& id) const;

  // From the I/O thread, as the live simulation publishes: cheap (copies into the recording's
  // queue), nothing when no recording is under way.
  void on_batch(const StateBatch& b);
  void on_event(const Json& event);

 private:
  struct Entry {
    std::string id, status, started, finished;
    std::filesystem::path file;
    long seq = 0;  // order of start
  };
  struct Active {
    std::string id, started;
    std::unique_ptr<io::RunRecording> rec;
    const void* columns = nullptr;  // the last batch's columns (they change with the plant)
    double last_t = -1.0;
    int segment = -1;
    Json metrics;  // the running segment's, from the last batch
    bool adaptive = false;
  };

  static void finish(Active& a);

  const std::filesystem::path dir_;
  ConfigSource config_;
  mutable std::mutex mu_;  // entries_ and active_: the I/O thread and the disk thread
  std::map<std::string, Entry> entries_;
  std::optional<Active> active_;
  long seq_ = 0;
};

}  // namespace auvtune::server
