// The server's shared state (http_server.hpp's Server::Impl): the parts of the HTTP layer
// (http/), the route files (routes/) and http_server.cpp all see it. Everything here lives on
// the one I/O thread unless it says otherwise.
#pragma once

#include <atomic>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "experiment_store.hpp"
#include "http/beast.hpp"
#include "http/responses.hpp"
#include "http/router.hpp"
#include "http/session_base.hpp"
#include "http/static_files.hpp"
#include "http_server.hpp"
#include "live_recordings.hpp"
#include "live_sim.hpp"
#include "preset_store.hpp"
#include "render_service.hpp"
#include "scene/camera.hpp"
#include "sweep_store.hpp"
#include "tune_store.hpp"

namespace auvtune::server {

class WsSession;
namespace foxglove {
class Hub;
}

// What a live snapshot draws (POST /api/snapshot, the Foxglove snapshot service).
struct SnapshotParams {
  render::CameraPreset camera = render::CameraPreset::kIso;
  int width_px = 1280, height_px = 720;
  double trail_s = 120.0;
};
// The snapshot request's keys (camera, size, trail_s), each optional; a refusal names the field
// and what is valid. `extra` keys are left to the caller.
std::optional<ErrorBody> snapshot_params(const Json& body, SnapshotParams& out,
                                         const std::vector<std::string>& extra = {});

// A connection's place in the server's counts, by address; given back when the last of its
// HTTP session or its WebSocket lets go of it (all on the I/O thread).
struct ConnectionSlot {
  Server::Impl& srv;
  asio::ip::address address;
  ConnectionSlot(Server::Impl& s, asio::ip::address a);
  ~ConnectionSlot();
  ConnectionSlot(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(const ConnectionSlot&) = delete;
};

struct Server::Impl {
  ServerOptions opt;
  asio::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  asio::signal_set signals{ioc, SIGINT, SIGTERM};
  std::string token;
  std::set<std::string> allowed_origins;
  std::map<std::string, StaticFile> static_files;
  std::unique_ptr<ExperimentStore> experiments;
  std::unique_ptr<SweepStore> sweeps;
  std::unique_ptr<TuneStore> tunes;
  std::unique_ptr<PresetStore> presets;  // disk thread only
  std::unique_ptr<RenderService> render;  // pictures: its own thread and OSMesa contexts

  // What a live snapshot shows, kept from the batches as they pass (I/O thread only): the latest
  // sample and a trail of positions at most kTrailSpacing_s apart, kTrailSeconds long.
  static constexpr double kTrailSpacing_s = 0.05, kTrailSeconds = 120.0;
  std::optional<engine::ControlSample> scene_latest;
  std::deque<std::pair<double, engine::Vec3>> scene_trail;  // (t, p_N)
  asio::thread_pool disk_pool{1};  // experiment requests: fsyncs and file reads
  // GET /api/analysis: one thread at nice +10, at most kMaxAnalyses waiting or running.
  asio::thread_pool analysis_pool{1};
  static constexpr int kMaxAnalyses = 4;
  std::atomic<int> analyses_waiting{0};
  std::unique_ptr<LiveRecordings> recordings;  // before live: it outlives the batches' hooks
  std::unique_ptr<foxglove::Hub> foxglove;     // /foxglove's fan-out; before live, likewise
  std::unique_ptr<LiveSim> live;
  std::set<std::shared_ptr<WsSession>> clients;
  size_t connections = 0;
  std::map<asio::ip::address, size_t> connections_by_address;
  size_t unauthenticated_ws = 0;
  long session_counter = 0;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  double broadcast_us_max = 0.0, broadcast_us_sum = 0.0;  // fan-out cost on the I/O thread
  long broadcasts = 0;

  Router router;

  explicit Impl(ServerOptions o);
  void accept();
  // One file per domain (routes/): the live simulation, experiments, sweeps, tunes, pictures,
  // presets, the linear analysis.
  void add_live_routes();
  void add_experiment_routes();
  void add_sweep_routes();
  void add_tune_routes();
  void add_picture_routes();
  void add_preset_routes();
  void add_analysis_routes();
  void add_recording_routes();
  // A command for the simulation thread; its answer is sent from the session's executor.
  void command(const std::shared_ptr<HttpSessionBase>& s, const Request& req, std::string type, Json body);
  // Experiment and sweep requests touch the disk (fsyncs, result files): `work` runs on the disk
  // thread, so the I/O thread that streams the live simulation never waits for it.
  void on_disk(const std::shared_ptr<HttpSessionBase>& s, const Request& req,
               std::function<http::message_generator(unsigned, bool)> work);
  // Host and Origin: before anything else, for every request and upgrade.
  std::optional<ErrorBody> check_host_origin(const Request& req, bool websocket) const;
  // The token (bearer header or cookie) and the Content-Type of a REST request.
  std::optional<ErrorBody> check_request(const Request& req) const;
  // The request proves the token (header, cookie or ?token=), or none is needed.
  bool authenticated(const Request& req) const;
  // The token in the Authorization header or the cookie (REST takes no ?token=).
  bool carries_token(const Request& req) const;
  void broadcast_batch(std::shared_ptr<const StateBatch> batch);
  void broadcast_event(const Json& event);
  Json hello(const std::string& session) const;
  // The live scene as a PNG for the Foxglove snapshot service: done(true, {"t", "media_type",
  // "bytes", "png_base64" | "path"}) or done(false, {"message"}), on the I/O thread.
  void foxglove_snapshot(const Json& request, std::function<void(bool, Json)> done);
  // The latest sample's scene with trail_s seconds of path, or nothing before the first batch.
  std::optional<render::SceneFrame> live_frame(double trail_s) const;
  void snapshot_when_ready(std::shared_ptr<HttpSessionBase> s, const Request& req,
                           render::CameraPreset camera, int w, int h, double trail_s, int tries_left);
  // The experiment's cached report page, streamed from disk, if there is one.
  std::optional<http::response<http::file_body>> cached_report(const std::string& id, unsigned version,
                                                               bool keep_alive) const;
  // Runs `work` on the render thread and sends its response from the session's executor.
  void render_then_send(std::shared_ptr<HttpSessionBase> s, unsigned version, bool keep,
                        std::function<http::message_generator(RenderService::Context&, unsigned, bool)> work);
};

// {"t", "running", "speed", "fault"} of the live run.
Json status_json(const LiveStatus& st);

}  // namespace auvtune::server
