// The live simulation over REST (PROTOCOL.md "Commands", "REST reads"): reads answer from the
// simulation's snapshots; commands go to the simulation thread and come back with its answer.
#include "foxglove/hub.hpp"
#include "openapi.hpp"
#include "routes/route_helpers.hpp"
#include "version.hpp"

namespace auvtune::server {
using namespace routes;

void Server::Impl::add_live_routes() {
  auto with_body = [this](std::string type) {
    return [this, type](S s, const Request& req, P&) {
      if (auto b = body_of(s, req)) command(s, req, type, *b);
    };
  };
  router.add(http::verb::get, "/api/health", [this](S s, const Request& req, P&) {
    const LiveStatus st = live->status();
    ok(s, req, {{"status", "ok"}, {"protocol", kProtocolVersion}, {"version", engine::engine_version()},
                {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()},
                {"clients", clients.size()},
                {"foxglove", {{"clients", foxglove->clients()},
                              {"fanout_us_max", foxglove->fanout_us_max()},
                              {"fanout_us_mean", foxglove->fanout_us_mean()}}},
                {"sim", {{"t", st.t_s}, {"running", st.running},
                         {"speed", st.speed == 0.0 ? Json("max") : Json(st.speed)},
                         {"fault", st.fault ? Json(*st.fault) : Json(nullptr)},
                         {"missed_deadlines", st.missed_deadlines}, {"max_lag_s", st.max_lag_s},
                         {"steps", st.steps}}},
                {"publish", {{"handoff_us_max", st.handoff_us_max}, {"handoff_us_mean", st.handoff_us_mean},
                             {"broadcast_us_max", broadcast_us_max},
                             {"broadcast_us_mean", broadcasts ? broadcast_us_sum / broadcasts : 0.0},
                             {"batches", broadcasts}}}});
  });
  router.add(http::verb::get, "/api/config", [this](S s, const Request& req, P&) { ok(s, req, live->config_json()); });
  router.add(http::verb::get, "/api/state", [this](S s, const Request& req, P&) {
    Json j = live->state_json();
    j["status"] = status_json(live->status());
    ok(s, req, j);
  });
  router.add(http::verb::get, "/api/openapi.json", [](S s, const Request& req, P&) { ok(s, req, Json::parse(openapi_document())); });
  router.add(http::verb::put, "/api/controller", with_body("set_controller"));
  router.add(http::verb::put, "/api/gains/{controller}", [this](S s, const Request& req, P& p) {
    auto b = body_of(s, req);
    if (!b) return;
    const std::string c = p["controller"];
    if (c != "pid" && c != "adaptive")
      return err(s, req, http::status::not_found, "not_found", "no controller " + c + "; valid: pid, adaptive",
                 "controller");
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed", "the body must be an object {\"gains\": {...}}");
    Json body = *b;
    // Accept the gains object itself as well as {"gains": {...}}; the controller is the path's.
    if (!body.contains("gains")) body = Json{{"gains", body}};
    for (const auto& [key, value] : body.items())
      if (key != "gains")
        return err(s, req, http::status::unprocessable_entity, "invalid",
                   "unknown key " + key + "; valid keys: gains (the controller is in the path)", key);
    body["controller"] = c;
    command(s, req, "set_gains", body);
  });
  router.add(http::verb::get, "/api/plant", [this](S s, const Request& req, P&) {
    ok(s, req, live->config_json()["plant"]);
  });
  router.add(http::verb::put, "/api/plant", [this](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body must be an object: the plant parts to change, or {\"plant\": {...}}");
    // The plant object itself, or {"plant": {...}} as the WebSocket command has it.
    Json body = b->contains("plant") ? *b : Json{{"plant", *b}};
    command(s, req, "set_plant", body);
  });
  router.add(http::verb::put, "/api/setpoint", [this](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    // An empty body would replace the schedule with a hold of the current row: say so instead.
    if (b->is_null())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body is empty; valid: an object {\"phi_deg\", \"theta_deg\", \"psi_deg\", \"u\"} (each optional)");
    command(s, req, "set_setpoint", *b);
  });
  router.add(http::verb::put, "/api/schedule", with_body("set_schedule"));
  router.add(http::verb::post, "/api/sim/pause", with_body("pause"));
  router.add(http::verb::post, "/api/sim/resume", with_body("resume"));
  router.add(http::verb::post, "/api/sim/step", with_body("step"));
  router.add(http::verb::post, "/api/sim/reset", with_body("reset"));
  router.add(http::verb::put, "/api/sim/speed", with_body("set_speed"));
}

}  // namespace auvtune::server
