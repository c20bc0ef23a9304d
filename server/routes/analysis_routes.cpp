// Linear analysis of the live loop over REST (issue 14; PROTOCOL.md "Analysis"). The query is
// checked on the I/O thread, the loop's snapshot is taken by the simulation thread between two
// steps (a copy, microseconds), and analyze() runs on the analysis thread: neither the live
// simulation nor the I/O thread that streams it waits for the 0.1 to 1 s an analysis takes.
#include "analysis_request.hpp"
#include "http/security.hpp"
#include "routes/route_helpers.hpp"

namespace auvtune::server {
using namespace routes;

void Server::Impl::add_analysis_routes() {
  router.add(http::verb::get, "/api/analysis", [this](S s, const Request& req, P&) {
    const auto pairs = decode_query(std::string(req.target()));
    if (!pairs)
      return err(s, req, http::status::bad_request, "malformed",
                 "the query has a bad percent escape; valid: %XX with two hex digits", "query");
    AnalysisQuery q;
    try {
      q = parse_analysis_query(*pairs);
    } catch (const engine::ConfigError& e) {
      std::string msg = e.what();
      if (msg.rfind("config error: ", 0) == 0) msg = msg.substr(14);
      return err(s, req, http::status::bad_request, "invalid", msg, e.field());
    }
    // Bounded: a client that asks faster than the analyses run gets 503, not a growing queue.
    if (analyses_waiting.fetch_add(1) >= kMaxAnalyses) {
      --analyses_waiting;
      return err(s, req, http::status::service_unavailable, "busy",
                 std::to_string(kMaxAnalyses) + " analyses are queued; retry later");
    }
    const unsigned v = req.version();
    const bool k = req.keep_alive();
    live->read_loop([this, s, q, v, k](LoopSnapshot snap) {
      // On the simulation thread: hand the copy over and return to stepping.
      asio::post(analysis_pool, [this, s, q, v, k, snap = std::move(snap)] {
        std::optional<http::message_generator> res;
        try {
          if (!q.at_trim && snap.fault)
            res.emplace(json_response(http::status::conflict,
                                      error_json("conflict", "at = live: the live run faulted (" + *snap.fault +
                                                                 "), its state is no operating point; valid: "
                                                                 "reset the run, or at=trim",
                                                 "at"),
                                      v, k));
          else
            res.emplace(json_response(http::status::ok, run_analysis(q, snap), v, k));
        } catch (const engine::ConfigError& e) {
          // A trim that does not exist at the asked attitude: the field in the query's terms.
          res.emplace(invalid(e, v, k));
        } catch (const std::exception& e) {
          res.emplace(failure_response(e, v, k));
        }
        --analyses_waiting;
        asio::post(s->executor(), [s, res = std::move(res)]() mutable { s->send(std::move(*res)); });
      });
    });
  });
}

}  // namespace auvtune::server
