// Sweeps over REST (PROTOCOL.md "Sweeps").
#include "routes/route_helpers.hpp"

namespace auvtune::server {
using namespace routes;

void Server::Impl::add_sweep_routes() {
  // Sweeps (issue 6): validated on the disk thread (the spec reads config files), run on the
  // sweep store's own thread pool; progress goes to every client as "sweep" events.
  auto no_sweep = [](const std::string& id, unsigned v, bool k) {
    return json_response(http::status::not_found, error_json("not_found", "no sweep " + id, "id"), v, k);
  };
  router.add(http::verb::post, "/api/sweeps", [this](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed", "the body must be an object {\"spec\": {...}, \"force\": false}");
    on_disk(s, req, [this, body = *b](unsigned v, bool k) {
      try {
        return json_response(http::status::accepted, sweeps->submit(body), v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
    });
  });
  router.add(http::verb::get, "/api/sweeps", [this](S s, const Request& req, P&) {
    on_disk(s, req, [this](unsigned v, bool k) { return json_response(http::status::ok, sweeps->list(), v, k); });
  });
  router.add(http::verb::get, "/api/sweeps/{id}", [this, no_sweep](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], no_sweep](unsigned v, bool k) {
      if (auto j = sweeps->get(id)) return json_response(http::status::ok, *j, v, k);
      return no_sweep(id, v, k);
    });
  });
  router.add(http::verb::post, "/api/sweeps/{id}/cancel", [this, no_sweep](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], no_sweep](unsigned v, bool k) {
      switch (sweeps->cancel(id)) {
        case SweepStore::CancelResult::kCancelled:
          return json_response(http::status::ok, {{"id", id}, {"status", "cancelled"}}, v, k);
        case SweepStore::CancelResult::kCancelling:
          return json_response(http::status::accepted, {{"id", id}, {"status", "cancelling"}}, v, k);
        case SweepStore::CancelResult::kFinal:
          return json_response(http::status::conflict,
                               error_json("conflict", "sweep " + id + " has already ended", "id"), v, k);
        case SweepStore::CancelResult::kNotFound:
          break;
      }
      return no_sweep(id, v, k);
    });
  });
  router.add(http::verb::get, "/api/sweeps/{id}/summary.csv", [this](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"]](unsigned v, bool k) {
      return csv_or_404(sweeps->summary_csv_path(id), "no summary for sweep " + id + " (unknown, or not done)", v, k);
    });
  });
}

}  // namespace auvtune::server
