// Pictures (PROTOCOL.md "Pictures"): live snapshots and experiment reports, made on the render
// thread (render_then_send); a full queue answers 503.
#include <cstdio>

#include "analysis_figures.hpp"
#include "report.hpp"
#include "tune_section.hpp"
#include "http/security.hpp"
#include "routes/route_helpers.hpp"
#include "io/results_json.hpp"

namespace auvtune::server {
using namespace routes;

std::optional<ErrorBody> snapshot_params(const Json& body, SnapshotParams& out,
                                         const std::vector<std::string>& extra) {
  auto invalid = [](std::string message, std::string field) {
    return ErrorBody{http::status::unprocessable_entity, "invalid", std::move(message),
                     std::move(field)};
  };
  for (const auto& [k, v] : body.items()) {
    if (k == "camera") {
      const auto c = v.is_string() ? render::parse_camera(v.get<std::string>()) : std::nullopt;
      if (!c)
        return invalid("camera = " + v.dump() + " is not a camera; valid: iso, side, top, chase",
                       "camera");
      out.camera = *c;
    } else if (k == "size") {
      try {
        if (!v.is_string())
          throw std::invalid_argument("size = " + v.dump() + " is not a string \"WxH\"");
        std::tie(out.width_px, out.height_px) = render::parse_size("size", v.get<std::string>());
      } catch (const std::invalid_argument& e) {
        return invalid(std::string(e.what()) + " (each side 1 to " +
                           std::to_string(render::kMaxImageSidePx) + ")",
                       "size");
      }
    } else if (k == "trail_s") {
      if (!v.is_number() || !(v.get<double>() >= 0.0) ||
          v.get<double>() > Server::Impl::kTrailSeconds)
        return invalid("trail_s = " + v.dump() + " is out of range; valid: [0, " +
                           std::to_string(int(Server::Impl::kTrailSeconds)) + "] s",
                       "trail_s");
      out.trail_s = v.get<double>();
    } else if (std::find(extra.begin(), extra.end(), k) == extra.end()) {
      std::string valid = "camera, size, trail_s";
      for (const auto& e : extra) valid += ", " + e;
      return invalid("unknown key " + k + "; valid keys: " + valid, k);
    }
  }
  return std::nullopt;
}

void Server::Impl::add_picture_routes() {
  // Pictures (issue 5) run on the render thread (render_then_send); a full queue answers 503.
  router.add(http::verb::post, "/api/snapshot", [this](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    Json body = b->is_null() ? Json::object() : *b;
    if (!body.is_object())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body must be an object {\"camera\", \"size\", \"trail_s\"} (all optional)");
    SnapshotParams sp;
    if (auto e = snapshot_params(body, sp))
      return err(s, req, e->status, e->code, e->message, e->field);
    snapshot_when_ready(s, req, sp.camera, sp.width_px, sp.height_px, sp.trail_s, 10);
  });
  // A report is rendered once, on the render thread, and cached beside the experiment
  // (report.html); later requests stream that file. The render thread is serial, so a second
  // request that queued behind the first finds the page the first one stored.
  // With ?tune=ID the report gains the tune's section (convergence, Pareto front, best gains
  // against the start); that page depends on two stores, so it is rendered each time, not cached.
  router.add(http::verb::get, "/api/experiments/{id}/report", [this](S s, const Request& req, P& p) {
    const std::string id = p["id"];
    std::optional<std::filesystem::path> tune_dir;
    if (auto tune = query_param(std::string(req.target()), "tune")) {
      const auto f = tunes->folder_of(*tune);
      if (!f)
        return s->send(json_response(http::status::not_found,
                                     error_json("not_found", "no tune " + *tune, "tune"), req.version(),
                                     req.keep_alive()));
      if (f->second != TuneStatus::kDone)
        return s->send(json_response(
            http::status::conflict,
            error_json("conflict",
                       "tune " + *tune + " is " + to_string(f->second) +
                           "; a report's tuning section needs a finished tune (valid: status done)",
                       "tune"),
            req.version(), req.keep_alive()));
      tune_dir = f->first;
    }
    if (!tune_dir)
      if (auto cached = cached_report(id, req.version(), req.keep_alive())) return s->send(std::move(*cached));
    render_then_send(s, req.version(), req.keep_alive(),
                     [this, id, tune_dir](RenderService::Context&, unsigned v, bool k) -> http::message_generator {
      if (!tune_dir)
        if (auto cached = cached_report(id, v, k)) return std::move(*cached);
      const auto j = experiments->get(id);
      if (!j)
        return json_response(http::status::not_found, error_json("not_found", "no experiment " + id, "id"), v, k);
      if ((*j)["metrics"].is_null() || (*j)["config"].is_null())
        return json_response(http::status::conflict,
                             error_json("conflict", "experiment " + id + " is " + (*j)["status"].get<std::string>() +
                                                        "; a report needs a finished run", "id"),
                             v, k);
      engine::Config cfg;
      try {
        cfg = io::config_from_json((*j)["config"]);
      } catch (const engine::ConfigError& e) {
        // Stored by an older engine whose config this one no longer reads.
        return json_response(http::status::conflict,
                             error_json("conflict",
                                        "experiment " + id + "'s stored config no longer reads in this engine: " +
                                            e.what(),
                                        "config." + e.field()),
                             v, k);
      }
      // The stored config run again: the engine is deterministic, so this is the stored run at
      // the full control rate; a difference from the stored metrics is reported, not hidden.
      // capture_run keeps bounded memory whatever the duration (figures decimated min/max).
      render::CapturedRun run = render::capture_run(cfg);
      render::Report rep = render::build_report({run});
      rep.title += " (experiment " + id + ")";
      // The linear analysis of the experiment's controller at the end of its run (issue 14).
      rep.figure_sections.push_back(render::build_analysis_section(render::report_analysis(cfg)));
      if (io::to_json(run.metrics) != (*j)["metrics"])
        rep.notes.push_back("this engine's rerun gives metrics that differ from the stored ones "
                            "(the engine changed since the experiment ran); the report shows the rerun");
      if (tune_dir) {
        try {
          rep.figure_sections.push_back(render::build_tune_section(*tune_dir, {}, "tune"));
        } catch (const engine::ConfigError& e) {
          return json_response(http::status::conflict, error_json("conflict", e.what(), "tune"), v, k);
        }
      }
      std::string html = render::report_html(rep, true);
      if (tune_dir) {
        Response res = text_response(http::status::ok, std::move(html), "text/html; charset=utf-8", v, k);
        res.set("Content-Security-Policy", kReportCsp);
        return res;
      }
      try {
        experiments->store_report(id, html);
      } catch (const std::out_of_range&) {
        return json_response(http::status::not_found, error_json("not_found", "no experiment " + id, "id"), v, k);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "report of %s not cached: %s\n", id.c_str(), e.what());  // still answered
      }
      Response res = text_response(http::status::ok, std::move(html), "text/html; charset=utf-8", v, k);
      res.set("Content-Security-Policy", kReportCsp);
      return res;
    });
  });
}

}  // namespace auvtune::server
