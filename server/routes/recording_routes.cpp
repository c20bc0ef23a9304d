// Live recordings (PROTOCOL.md "Recordings", issue 15): start and stop on the disk thread (they
// create, fsync and rename files), the list, and the files streamed from disk.
#include "routes/route_helpers.hpp"

namespace auvtune::server {
using namespace routes;

void Server::Impl::add_recording_routes() {
  auto conflict = [](const std::string& msg, unsigned v, bool k) {
    return json_response(http::status::conflict, error_json("conflict", msg, ""), v, k);
  };
  router.add(http::verb::post, "/api/recording/start", [this, conflict](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    on_disk(s, req, [this, body = *b, conflict](unsigned v, bool k) -> http::message_generator {
      try {
        return json_response(http::status::ok, recordings->start(body), v, k);
      } catch (const LiveRecordings::Conflict& e) {
        return conflict(e.what(), v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
    });
  });
  router.add(http::verb::post, "/api/recording/stop", [this, conflict](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    on_disk(s, req, [this, conflict](unsigned v, bool k) -> http::message_generator {
      try {
        return json_response(http::status::ok, recordings->stop(), v, k);
      } catch (const LiveRecordings::Conflict& e) {
        return conflict(e.what(), v, k);
      }
    });
  });
  router.add(http::verb::get, "/api/recordings", [this](S s, const Request& req, P&) {
    on_disk(s, req, [this](unsigned v, bool k) { return json_response(http::status::ok, recordings->list(), v, k); });
  });
  router.add(http::verb::get, "/api/recordings/{id}/recording.mcap", [this](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"]](unsigned v, bool k) -> http::message_generator {
      if (const auto path = recordings->path(id)) {
        if (auto res = file_response(*path, "application/octet-stream", v, k)) {
          res->set(http::field::content_disposition, "attachment; filename=\"" + id + ".mcap\"");
          return std::move(*res);
        }
      }
      return json_response(http::status::not_found,
                           error_json("not_found", "no finished recording " + id, "id"), v, k);
    });
  });
}

}  // namespace auvtune::server
