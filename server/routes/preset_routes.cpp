// Gain presets over REST (PROTOCOL.md "Presets", issue 16): named gain sets in the data folder,
// saved, listed, applied to the live simulation and deleted. Every change goes to every client
// as a "preset" event, so each dashboard's list stays current.
#include "routes/route_helpers.hpp"

namespace auvtune::server {
using namespace routes;

void Server::Impl::add_preset_routes() {
  auto not_found = [](const std::string& name, unsigned v, bool k) {
    return json_response(http::status::not_found, error_json("not_found", "no preset " + name, "name"), v, k);
  };
  auto announce = [this](const std::string& name, const char* action) {
    const Json ev = {{"type", "event"}, {"event", "preset"}, {"name", name}, {"action", action}};
    asio::post(ioc, [this, ev] { broadcast_event(ev); });
  };
  router.add(http::verb::get, "/api/presets", [this](S s, const Request& req, P&) {
    on_disk(s, req, [this](unsigned v, bool k) { return json_response(http::status::ok, presets->list(), v, k); });
  });
  router.add(http::verb::get, "/api/presets/{name}", [this, not_found](S s, const Request& req, P& p) {
    on_disk(s, req, [this, name = p["name"], not_found](unsigned v, bool k) {
      try {
        if (auto j = presets->get(name)) return json_response(http::status::ok, *j, v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
      return not_found(name, v, k);
    });
  });
  router.add(http::verb::put, "/api/presets/{name}", [this, announce](S s, const Request& req, P& p) {
    auto b = body_of(s, req);
    if (!b) return;
    on_disk(s, req, [this, name = p["name"], body = *b, announce](unsigned v, bool k) {
      try {
        bool created = false;
        Json j = presets->put(name, body, created);
        announce(name, created ? "created" : "replaced");
        return json_response(created ? http::status::created : http::status::ok, j, v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
    });
  });
  router.add(http::verb::delete_, "/api/presets/{name}", [this, not_found, announce](S s, const Request& req, P& p) {
    on_disk(s, req, [this, name = p["name"], not_found, announce](unsigned v, bool k) {
      try {
        if (!presets->remove(name)) return not_found(name, v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
      announce(name, "deleted");
      return json_response(http::status::ok, {{"name", name}, {"status", "deleted"}}, v, k);
    });
  });
}

}  // namespace auvtune::server
