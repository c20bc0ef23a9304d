// Tunes over REST (PROTOCOL.md "Tunes").
#include "routes/route_helpers.hpp"

namespace auvtune::server {
using namespace routes;

void Server::Impl::add_tune_routes() {
  // Tunes (issue 13): validated on the disk thread (the spec reads the scenarios' config files),
  // run on the tune store's own thread at nice +10; progress goes to every client as "tune"
  // events. Body limits, the token and the JSON depth are checked by body_of and the router as
  // for every route.
  auto no_tune = [](const std::string& id, unsigned v, bool k) {
    return json_response(http::status::not_found, error_json("not_found", "no tune " + id, "id"), v,
                         k);
  };
  router.add(http::verb::post, "/api/tunes", [this](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body must be an object {\"spec\": {...}}");
    on_disk(s, req, [this, body = *b](unsigned v, bool k) {
      try {
        return json_response(http::status::accepted, tunes->submit(body), v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
    });
  });
  router.add(http::verb::get, "/api/tunes", [this](S s, const Request& req, P&) {
    on_disk(s, req, [this](unsigned v, bool k) {
      return json_response(http::status::ok, tunes->list(), v, k);
    });
  });
  router.add(http::verb::get, "/api/tunes/{id}", [this, no_tune](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], no_tune](unsigned v, bool k) {
      if (auto j = tunes->get(id)) return json_response(http::status::ok, *j, v, k);
      return no_tune(id, v, k);
    });
  });
  router.add(
      http::verb::post, "/api/tunes/{id}/cancel", [this, no_tune](S s, const Request& req, P& p) {
        on_disk(s, req, [this, id = p["id"], no_tune](unsigned v, bool k) {
          switch (tunes->cancel(id)) {
            case TuneStore::CancelResult::kCancelled:
              return json_response(http::status::ok, {{"id", id}, {"status", "cancelled"}}, v, k);
            case TuneStore::CancelResult::kCancelling:
              return json_response(http::status::accepted, {{"id", id}, {"status", "cancelling"}},
                                   v, k);
            case TuneStore::CancelResult::kFinal:
              return json_response(
                  http::status::conflict,
                  error_json("conflict", "tune " + id + " has already ended", "id"), v, k);
            case TuneStore::CancelResult::kNotFound:
              break;
          }
          return no_tune(id, v, k);
        });
      });
}

}  // namespace auvtune::server
