// Scripted experiments (PROTOCOL.md "Experiments"): validated and queued on the disk thread, run
// on the store's workers; their CSVs and MCAP recordings stream from disk.
#include "routes/route_helpers.hpp"

namespace auvtune::server {
using namespace routes;

void Server::Impl::add_experiment_routes() {
  // Experiments touch the disk (fsyncs, result files): that work runs on the disk thread, so
  // the I/O thread that streams the live simulation never waits for it.
  auto not_found = [](const std::string& id, unsigned v, bool k) {
    return json_response(http::status::not_found, error_json("not_found", "no experiment " + id, "id"), v, k);
  };
  router.add(http::verb::post, "/api/experiments", [this](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body must be an object {\"scenario\", \"controller\", \"overrides\", \"timeseries_rate_hz\"}");
    on_disk(s, req, [this, body = *b](unsigned v, bool k) {
      try {
        const std::string id = experiments->submit(body);
        return json_response(http::status::accepted, {{"id", id}, {"status", "queued"}}, v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
    });
  });
  router.add(http::verb::get, "/api/experiments", [this](S s, const Request& req, P&) {
    on_disk(s, req, [this](unsigned v, bool k) { return json_response(http::status::ok, experiments->list(), v, k); });
  });
  router.add(http::verb::get, "/api/experiments/{id}", [this, not_found](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], not_found](unsigned v, bool k) {
      if (auto j = experiments->get(id)) return json_response(http::status::ok, *j, v, k);
      return not_found(id, v, k);
    });
  });
  router.add(http::verb::get, "/api/experiments/{id}/timeseries.csv", [this](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"]](unsigned v, bool k) {
      return csv_or_404(experiments->timeseries_path(id), "no time series for experiment " + id, v, k);
    });
  });
  // The run's MCAP recording (issue 15), streamed from disk like the CSV.
  router.add(http::verb::get, "/api/experiments/{id}/run.mcap", [this](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"]](unsigned v, bool k) -> http::message_generator {
      if (const auto path = experiments->mcap_path(id)) {
        if (auto res = file_response(*path, "application/octet-stream", v, k)) {
          res->set(http::field::content_disposition, "attachment; filename=\"" + id + ".mcap\"");
          return std::move(*res);
        }
      }
      return json_response(http::status::not_found,
                           error_json("not_found", "no MCAP recording for experiment " + id, "id"), v, k);
    });
  });
  router.add(http::verb::delete_, "/api/experiments/{id}", [this, not_found](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], not_found](unsigned v, bool k) {
      switch (experiments->remove(id)) {
        case ExperimentStore::RemoveResult::kRemoved:
          return json_response(http::status::ok, {{"ok", true}, {"id", id}}, v, k);
        case ExperimentStore::RemoveResult::kNotFound:
          break;
      }
      return not_found(id, v, k);
    });
  });
  router.add(http::verb::post, "/api/experiments/{id}/cancel", [this, not_found](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], not_found](unsigned v, bool k) {
      switch (experiments->cancel(id)) {
        case ExperimentStore::CancelResult::kCancelled:
          return json_response(http::status::ok, {{"id", id}, {"status", "cancelled"}}, v, k);
        case ExperimentStore::CancelResult::kCancelling:
          return json_response(http::status::accepted, {{"id", id}, {"status", "cancelling"}}, v, k);
        case ExperimentStore::CancelResult::kFinal:
          return json_response(http::status::conflict,
                               error_json("conflict", "experiment " + id + " has already ended", "id"), v, k);
        case ExperimentStore::CancelResult::kNotFound:
          break;
      }
      return not_found(id, v, k);
    });
  });
}

}  // namespace auvtune::server
