// The server as a whole: binding, the stores, the live simulation and its fan-out to the
// WebSocket clients, the order of the access checks, and the helpers the route files share.
// The HTTP and WebSocket sessions are in http/, the routes by domain in routes/.
#include "http_server.hpp"

#include <boost/asio/signal_set.hpp>
#include <cstdio>

#include "batch_json.hpp"
#include "foxglove/hub.hpp"
#include "foxglove/protocol.hpp"
#include "http/security.hpp"
#include "http/session.hpp"
#include "http/ws_session.hpp"
#include "io/atomic_file.hpp"
#include "report.hpp"
#include "server_impl.hpp"
#include "store_ids.hpp"

namespace auvtune::server {
using io::write_file_atomic;

Server::Impl::Impl(ServerOptions o) : opt(std::move(o)) {
  boost::system::error_code ec;
  const auto addr = asio::ip::make_address(opt.host, ec);
  if (ec) throw std::runtime_error("--host " + opt.host + " is not an IP address");
  const tcp::endpoint ep(addr, opt.port);
  acceptor.open(ep.protocol());
  acceptor.set_option(asio::socket_base::reuse_address(true));
  acceptor.bind(ep, ec);
  if (ec) throw std::runtime_error("cannot listen on " + opt.host + ":" + std::to_string(opt.port) + ": " + ec.message());
  acceptor.listen(asio::socket_base::max_listen_connections);
  const unsigned short port = acceptor.local_endpoint().port();

  std::filesystem::create_directories(opt.data_dir);
  if (!addr.is_loopback()) {
    // Off loopback a token guards everything: 24 random bytes, shown once, kept 0600.
    token = random_hex(24);
    const auto file = opt.data_dir / "token";
    // Created 0600 from the start: the token is never readable by others, even briefly.
    write_file_atomic(file, token + "\n",
                      std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    std::printf("auvtune: access token (also in %s): %s\n", file.c_str(), token.c_str());
  }
  for (const char* h : {"127.0.0.1", "localhost", "[::1]"})
    allowed_origins.insert("http://" + std::string(h) + ":" + std::to_string(port));
  if (!addr.is_loopback() && !addr.is_unspecified())
    allowed_origins.insert("http://" + opt.host + ":" + std::to_string(port));
  for (const auto& a : opt.allow_origins) allowed_origins.insert(a);
  if (!addr.is_loopback() && !addr.is_unspecified()) opt.allow_hosts.push_back(opt.host);
  static_files = load_static(opt.web_dir);

  experiments = std::make_unique<ExperimentStore>(opt.data_dir, opt.config_dir, opt.workers, opt.experiment_limits);
  auto to_clients = [this](const Json& e) {
    Json ev = e;
    ev["type"] = "event";
    asio::post(ioc, [this, ev] { broadcast_event(ev); });
  };
  experiments->set_listener(to_clients);
  sweeps = std::make_unique<SweepStore>(opt.data_dir, opt.config_dir, opt.workers);
  sweeps->set_listener(to_clients);
  tunes = std::make_unique<TuneStore>(opt.data_dir, opt.config_dir, opt.workers);
  tunes->set_listener(to_clients);
  presets = std::make_unique<PresetStore>(opt.data_dir);
  render = std::make_unique<RenderService>();
  // Live recordings (issue 15) read the batches and events on the I/O thread, after the clients.
  recordings = std::make_unique<LiveRecordings>(opt.data_dir, [this] {
    Json c = live->config_json();
    c.erase("live");
    return io::config_from_json(c);
  });
  engine::Config cfg = io::load_config({opt.config_dir, opt.scenario, {}});
  live = std::make_unique<LiveSim>(
      cfg, opt.config_dir, opt.stream_rate_hz,
      LiveSim::Hooks{[this](std::shared_ptr<const StateBatch> b) {
                       asio::post(ioc, [this, b = std::move(b)] {
                         broadcast_batch(b);
                         foxglove->on_batch(*b);
                         recordings->on_batch(*b);
                       });
                     },
                     [this](Json e) {
                       asio::post(ioc, [this, e = std::move(e)] {
                         broadcast_event(e);
                         foxglove->on_event(e);
                         recordings->on_event(e);
                       });
                     }},
      opt.max_schedule_rows);
  // The Foxglove endpoint (issue 15): its rates by topic, checked at start-up.
  std::map<foxglove::Channel, double> rates;
  for (const auto& [topic, hz] : opt.foxglove_rates_hz) {
    char text[64];
    std::snprintf(text, sizeof text, "%.17g", hz);
    foxglove::parse_rate(topic + "=" + text, rates);
  }
  foxglove = std::make_unique<foxglove::Hub>(ioc, *live, std::move(rates), [this] {
    Json c = live->config_json();
    c.erase("live");
    return io::config_from_json(c);
  });
  add_live_routes();
  add_experiment_routes();
  add_sweep_routes();
  add_tune_routes();
  add_picture_routes();
  add_preset_routes();
  add_analysis_routes();
  // The analysis thread yields to the live simulation as experiments and tunes do.
  asio::post(analysis_pool, [] { lower_thread_priority(10); });
  add_recording_routes();
}

void Server::Impl::broadcast_batch(std::shared_ptr<const StateBatch> batch) {
  const auto t0 = std::chrono::steady_clock::now();
  // The snapshot's trail: a point every kTrailSpacing_s; only the last sample is kept whole.
  if (!batch->samples.empty()) {
    if (scene_latest && batch->samples.front().t_s < scene_latest->t_s) scene_trail.clear();  // a reset
    for (const auto& smp : batch->samples)
      if (scene_trail.empty() || smp.t_s - scene_trail.back().first >= kTrailSpacing_s)
        scene_trail.emplace_back(smp.t_s, smp.x.p_N_m);
    scene_latest = batch->samples.back();
    while (scene_latest->t_s - scene_trail.front().first > kTrailSeconds) scene_trail.pop_front();
  }
  std::map<int, std::shared_ptr<const std::string>> by_rate;  // serialise once per decimation
  for (const auto& c : std::vector<std::shared_ptr<WsSession>>(clients.begin(), clients.end())) {
    auto& text = by_rate[c->decimation()];
    if (!text) text = batch_text(*batch, c->decimation());
    c->send_state(text);
  }
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  broadcast_us_max = std::max(broadcast_us_max, us);
  broadcast_us_sum += us;
  ++broadcasts;
}

void Server::Impl::broadcast_event(const Json& event) {
  auto text = std::make_shared<const std::string>(dump(event));
  for (const auto& c : std::vector<std::shared_ptr<WsSession>>(clients.begin(), clients.end()))
    if (c->authed()) c->send_control(text);  // events name gains, ids and clients' addresses
}

Json status_json(const LiveStatus& st) {
  return {{"t", st.t_s}, {"running", st.running},
          {"speed", st.speed == 0.0 ? Json("max") : Json(st.speed)},
          {"fault", st.fault ? Json(*st.fault) : Json(nullptr)}};
}

Json Server::Impl::hello(const std::string& session) const {
  const Json cfg = live->config_json();
  return {{"type", "hello"},
          {"protocol", kProtocolVersion},
          {"session", session},
          {"capabilities", Json::array({"state", "events", "commands", "stream_rate", "experiments", "sweeps", "tunes", "pictures", "analysis"})},
          {"config", cfg},
          {"controller", cfg["controller"]},
          {"gains", {{"pid", cfg["controllers"]["pid"]}, {"adaptive", cfg["controllers"]["adaptive"]}}},
          {"schedule", cfg["live"]},
          {"stream_rate_hz", live->streamed_rate_hz()},
          {"columns", batch_columns_json(*live->columns())},
          {"scenarios", live->scenario_names()},
          {"state", live->state_json()},
          {"finished_segments", live->finished_segments_json()},
          {"status", status_json(live->status())}};
}

std::optional<ErrorBody> Server::Impl::check_host_origin(const Request& req, bool ws) const {
  // Two Host headers: two parties could each read a different one.
  if (req.count(http::field::host) > 1) {
    return ErrorBody{http::status::bad_request, "bad_host", "the request has more than one Host header; valid: one",
                     "Host"};
  }
  const std::string host = host_of(req[http::field::host]);
  const bool host_ok = is_loopback_host(host) ||
                       std::find(opt.allow_hosts.begin(), opt.allow_hosts.end(), host) != opt.allow_hosts.end();
  if (!host_ok) {
    return ErrorBody{http::status::bad_request, "bad_host",
                     "Host " + std::string(req[http::field::host]) +
                         " is not this server; valid: a loopback name or address, or one given with --allow-host",
                     "Host"};
  }
  const bool changes_state = ws || req.method() == http::verb::put || req.method() == http::verb::post ||
                             req.method() == http::verb::delete_ || req.method() == http::verb::patch;
  const auto origin = req.find(http::field::origin);
  if (changes_state && origin != req.end() && !allowed_origins.count(std::string(origin->value()))) {
    return ErrorBody{http::status::forbidden, "bad_origin",
                     "Origin " + std::string(origin->value()) + " may not change this server", "Origin"};
  }
  return std::nullopt;
}

// The bearer header or the cookie. The cookie is set by a page load with ?token= (see
// token_redirect); SameSite=Strict keeps other sites' pages from sending it, and the Origin
// check stands as well.
bool Server::Impl::carries_token(const Request& req) const {
  const std::string auth(req[http::field::authorization]);
  if (auth.rfind("Bearer ", 0) == 0 && constant_time_equal(auth.substr(7), token)) return true;
  const auto c = cookie_value(req, kTokenCookie);
  return c && constant_time_equal(*c, token);
}

bool Server::Impl::authenticated(const Request& req) const {
  if (token.empty() || carries_token(req)) return true;
  const auto q = query_param(std::string(req.target()), "token");
  return q && constant_time_equal(*q, token);
}

std::optional<ErrorBody> Server::Impl::check_request(const Request& req) const {
  if (!token.empty()) {
    if (!carries_token(req)) {
      return ErrorBody{http::status::unauthorized, "unauthorized",
                       "this server needs Authorization: Bearer TOKEN (printed at start-up), or open "
                       "/?token=TOKEN once in a browser",
                       "Authorization"};
    }
  }
  if (req.method() == http::verb::put || req.method() == http::verb::post) {
    const std::string ct(req[http::field::content_type]);
    const std::string media = ct.substr(0, ct.find(';'));
    if (media != "application/json") {
      return ErrorBody{http::status::unsupported_media_type, "unsupported_media_type",
                       "Content-Type " + (ct.empty() ? std::string("(none)") : ct) +
                           " is not accepted; valid: application/json",
                       "Content-Type"};
    }
  }
  return std::nullopt;
}

void Server::Impl::command(const std::shared_ptr<HttpSessionBase>& s, const Request& req, std::string type,
                           Json body) {
  const unsigned version = req.version();
  const bool keep = req.keep_alive();
  auto ex = s->executor();
  live->post({std::move(type), std::move(body), s->who(), [s, ex, version, keep](CommandResult r) {
                asio::post(ex, [s, r = std::move(r), version, keep] {
                  if (r.ok) {
                    Json j = r.body;
                    j["ok"] = true;
                    s->send(json_response(http::status::ok, j, version, keep));
                  } else {
                    s->send(json_response(static_cast<http::status>(r.error.status),
                                          error_json(r.error.code, r.error.message, r.error.field), version, keep));
                  }
                });
              }});
}

void Server::Impl::on_disk(const std::shared_ptr<HttpSessionBase>& s, const Request& req,
                           std::function<http::message_generator(unsigned, bool)> work) {
  const unsigned version = req.version();
  const bool keep = req.keep_alive();
  asio::post(disk_pool, [s, work = std::move(work), version, keep] {
    std::optional<http::message_generator> res;
    try {
      res.emplace(work(version, keep));
    } catch (const std::exception& e) {
      res.emplace(failure_response(e, version, keep));
    }
    asio::post(s->executor(), [s, res = std::move(res)]() mutable { s->send(std::move(*res)); });
  });
}

// The live frame is copied here, on the I/O thread that owns the trail, and rendered on the
// render thread. Right after start-up there may be no batch yet: wait for one, 20 ms at a time.
void Server::Impl::snapshot_when_ready(std::shared_ptr<HttpSessionBase> s, const Request& req,
                                       render::CameraPreset camera, int w, int h, double trail_s,
                                       int tries_left) {
  if (!scene_latest) {
    if (tries_left <= 0) {
      s->send(json_response(http::status::service_unavailable,
                            error_json("busy", "no simulation sample yet; retry in a moment", ""),
                            req.version(), req.keep_alive()));
      return;
    }
    auto timer = std::make_shared<asio::steady_timer>(ioc, std::chrono::milliseconds(20));
    timer->async_wait([this, s, req, camera, w, h, trail_s, tries_left, timer](beast::error_code) {
      snapshot_when_ready(s, req, camera, w, h, trail_s, tries_left - 1);
    });
    return;
  }
  const render::SceneFrame frame = *live_frame(trail_s);
  Json cfg_doc = live->config_json();
  cfg_doc.erase("live");  // the running schedule, not part of a Config
  render_then_send(s, req.version(), req.keep_alive(),
                   [frame, camera, w, h, cfg_doc](RenderService::Context& ctx, unsigned v, bool k) {
    const engine::Config cfg = io::config_from_json(cfg_doc);
    render::SceneSetup setup;
    setup.tank = cfg.tank;
    setup.vehicle = cfg.vehicle;
    const auto png = render::encode_png(ctx.renderer(setup, w, h).render(frame, camera));
    Response res = text_response(http::status::ok, std::string(png.begin(), png.end()), "image/png", v, k);
    char t[32];
    std::snprintf(t, sizeof t, "%.6f", frame.t_s);
    res.set("X-Auvtune-Sim-Time", t);
    return res;
  });
}

std::optional<render::SceneFrame> Server::Impl::live_frame(double trail_s) const {
  if (!scene_latest) return std::nullopt;
  render::SceneFrame frame;
  frame.q_NB = scene_latest->x.q_NB;
  frame.p_N_m = scene_latest->x.p_N_m;
  frame.q_NB_desired = scene_latest->setpoint.attitude.q_ND;
  frame.t_s = scene_latest->t_s;
  for (const auto& [t, p] : scene_trail)
    if (scene_latest->t_s - t <= trail_s) frame.trail_N_m.push_back(p);
  frame.trail_N_m.push_back(frame.p_N_m);
  // The batches carry the contact flag, not the points: the marker goes at the vehicle.
  if (scene_latest->contact) frame.contacts_N_m.push_back(frame.p_N_m);
  return frame;
}

void Server::Impl::foxglove_snapshot(const Json& request, std::function<void(bool, Json)> done) {
  SnapshotParams sp;
  if (auto e = snapshot_params(request, sp, {"output"}))
    return done(false, {{"message", (e->field.empty() ? "" : e->field + ": ") + e->message}});
  const std::string output = request.value("output", "base64");
  if (output != "base64" && output != "path")
    return done(false, {{"message", "output = " + request["output"].dump() +
                                        " is not an output; valid: base64, path"}});
  const auto frame = live_frame(sp.trail_s);
  if (!frame) return done(false, {{"message", "no simulation sample yet; retry in a moment"}});
  Json cfg_doc = live->config_json();
  cfg_doc.erase("live");
  const std::filesystem::path dir = opt.data_dir / "snapshots";
  const bool queued = render->post([this, frame = *frame, sp, cfg_doc, output, dir,
                                    done](RenderService::Context& ctx) {
    bool ok = true;
    Json body;
    try {
      const engine::Config cfg = io::config_from_json(cfg_doc);
      render::SceneSetup setup;
      setup.tank = cfg.tank;
      setup.vehicle = cfg.vehicle;
      const auto png = render::encode_png(
          ctx.renderer(setup, sp.width_px, sp.height_px).render(frame, sp.camera));
      const std::string bytes(png.begin(), png.end());
      body = {{"t", frame.t_s}, {"media_type", "image/png"}, {"bytes", bytes.size()}};
      if (output == "path") {
        char name[64];
        std::snprintf(name, sizeof name, "foxglove-%.3f-%s.png", frame.t_s, random_hex(3).c_str());
        std::filesystem::create_directories(dir);
        write_file_atomic(dir / name, bytes);
        body["path"] = std::filesystem::absolute(dir / name).string();
      } else {
        body["png_base64"] = foxglove::base64(bytes);
      }
    } catch (const std::exception& e) {
      ok = false;
      body = {{"message", std::string("the snapshot failed: ") + e.what()}};
    }
    asio::post(ioc, [done, ok, body = std::move(body)] { done(ok, body); });
  });
  if (!queued)
    done(false, {{"message", "the renderer has " + std::to_string(RenderService::kMaxQueued) +
                                 " pictures queued; retry later"}});
}

std::optional<http::response<http::file_body>> Server::Impl::cached_report(const std::string& id,
                                                                           unsigned version,
                                                                           bool keep_alive) const {
  const auto path = experiments->report_path(id);
  if (!path) return std::nullopt;
  auto res = file_response(*path, "text/html; charset=utf-8", version, keep_alive);
  if (res) res->set("Content-Security-Policy", kReportCsp);
  return res;
}

void Server::Impl::render_then_send(std::shared_ptr<HttpSessionBase> s, unsigned version, bool keep,
                                    std::function<http::message_generator(RenderService::Context&, unsigned, bool)> work) {
  const bool queued = render->post([s, work = std::move(work), version, keep](RenderService::Context& ctx) {
    std::optional<http::message_generator> res;
    try {
      res.emplace(work(ctx, version, keep));
    } catch (const std::exception& e) {
      res.emplace(failure_response(e, version, keep));
    }
    asio::post(s->executor(), [s, res = std::move(res)]() mutable { s->send(std::move(*res)); });
  });
  if (!queued)
    s->send(json_response(http::status::service_unavailable,
                          error_json("busy", "the renderer has " + std::to_string(RenderService::kMaxQueued) +
                                                 " pictures queued; retry later", ""),
                          version, keep));
}

void Server::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec != asio::error::operation_aborted) accept();
      return;
    }
    beast::error_code ep_ec;
    const auto address = socket.remote_endpoint(ep_ec).address();
    const auto by_address = connections_by_address.find(address);
    const size_t from_address = by_address == connections_by_address.end() ? 0 : by_address->second;
    if (connections >= opt.max_connections) {
      refuse_busy(std::move(socket), "too many connections; retry later");
    } else if (from_address >= opt.max_connections_per_address) {
      refuse_busy(std::move(socket), "too many connections from " + address.to_string() + " (at most " +
                                         std::to_string(opt.max_connections_per_address) + "); retry later");
    } else {
      // The last reserved_auth_connections slots: only for a request that proves the token.
      const bool reserved_only =
          !token.empty() && connections + opt.reserved_auth_connections >= opt.max_connections;
      start_http_session(std::move(socket), *this, std::make_shared<ConnectionSlot>(*this, address), reserved_only);
    }
    accept();
  });
}

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Server::~Server() {
  stop();
  if (impl_->live) impl_->live->stop();
}

void Server::run() {
  impl_->signals.async_wait([this](beast::error_code, int) { stop(); });
  impl_->accept();
  impl_->live->start();
  impl_->ioc.run();
  impl_->live->stop();
}

void Server::stop() {
  asio::post(impl_->ioc, [impl = impl_.get()] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
    impl->ioc.stop();
  });
}

unsigned short Server::port() const { return impl_->acceptor.local_endpoint().port(); }
const std::string& Server::token() const { return impl_->token; }

std::vector<RouteInfo> Server::routes() const {
  std::vector<RouteInfo> out;
  for (const auto& r : impl_->router.routes()) out.push_back({std::string(http::to_string(r.method)), r.pattern});
  return out;
}

}  // namespace auvtune::server
