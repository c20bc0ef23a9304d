// `auvtune serve`: the live simulation streamed over WebSocket, steered over REST, with
// scripted experiments and sweeps beside it (server/PROTOCOL.md).
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "commands.hpp"
#include "foxglove/protocol.hpp"
#include "http_server.hpp"
#include "io/config_json.hpp"
#include "io/data_dirs.hpp"
#include "scene/scene_renderer.hpp"

namespace auvtune::app {
namespace {

server::ServerOptions serve_options(const Flags& f) {
  server::ServerOptions o;
  o.config_dir = config_dir_of(f);
  // The installed dashboard, or the build tree's web/dist (its placeholder page until built).
  if (auto v = f.get("--web")) {
    std::error_code ec;
    if (!std::filesystem::is_directory(*v, ec)) throw UsageError("--web " + *v + " is not a folder");
    o.web_dir = *v;
  } else {
    o.web_dir = io::data_dir(io::DataDir::kWeb);
  }
  // A bad AUVTUNE_ASSETS_DIR fails here, not at the first picture a client asks for.
  render::default_mesh_path();
  if (const char* home = std::getenv("AUVTUNE_DATA")) o.data_dir = home;
  if (auto v = f.get("--host")) o.host = *v;
  if (auto v = f.get("--port")) o.port = static_cast<unsigned short>(whole_number("--port", *v, 0, 65535));
  if (auto v = f.get("--data")) o.data_dir = *v;
  if (auto v = f.get("--scenario")) o.scenario = *v;
  o.allow_hosts = f.all("--allow-host");
  o.allow_origins = f.all("--allow-origin");
  if (auto v = f.get("--stream-rate")) o.stream_rate_hz = number("--stream-rate", *v, 1, 100000);
  for (const auto& spec : f.all("--foxglove-rate")) {
    // TOPIC=HZ, checked as the server reads it, so that a bad one is a usage error (exit 2).
    std::map<server::foxglove::Channel, double> checked;
    try {
      server::foxglove::parse_rate(spec, checked);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    const auto eq = spec.find('=');
    o.foxglove_rates_hz[spec.substr(0, eq)] = checked.begin()->second;
  }
  if (auto v = f.get("--workers")) o.workers = static_cast<int>(whole_number("--workers", *v, 0, 256));
  auto& lim = o.experiment_limits;
  if (auto v = f.get("--max-steps")) lim.max_steps = static_cast<double>(whole_number("--max-steps", *v, 1, 1000000000000));
  if (auto v = f.get("--max-rows")) lim.max_rows = static_cast<double>(whole_number("--max-rows", *v, 1, 1000000000000));
  if (auto v = f.get("--max-data-bytes"))
    lim.max_data_bytes = static_cast<double>(whole_number("--max-data-bytes", *v, 1, 1000000000000000));
  if (auto v = f.get("--max-schedule-rows"))
    o.max_schedule_rows = static_cast<size_t>(whole_number("--max-schedule-rows", *v, 1, 1000000));
  if (auto v = f.get("--max-connections"))
    o.max_connections = static_cast<size_t>(whole_number("--max-connections", *v, 1, 65536));
  if (auto v = f.get("--max-connections-per-address"))
    o.max_connections_per_address = static_cast<size_t>(whole_number("--max-connections-per-address", *v, 1, 65536));
  if (auto v = f.get("--request-timeout")) o.request_timeout_s = number("--request-timeout", *v, 0.1, 600);
  if (auto v = f.get("--auth-timeout")) o.ws_auth_timeout_s = number("--auth-timeout", *v, 0.1, 600);
  return o;
}

int serve(const Flags& f) {
  const server::ServerOptions o = serve_options(f);
  server::Server server(o);  // binds; a bad address or port in use is exit 1
  std::printf("auvtune: serving http://%s:%u (data in %s)\n",
              o.host.find(':') != std::string::npos ? ("[" + o.host + "]").c_str() : o.host.c_str(),
              server.port(), o.data_dir.c_str());
  std::fflush(stdout);
  server.run();
  return kExitOk;
}

}  // namespace

Command add_serve_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("serve", "The live server: WebSocket stream, REST, dashboard, experiments");
  auto flags = std::make_shared<FlagSet>(cmd);
  flags->value("--host", "listen address (default 127.0.0.1; off loopback a token is required)")
      .value("--port", "TCP port, 0 picks a free one (default 8080)")
      .value("--data", "the results folder (default ./data or $AUVTUNE_DATA)")
      .value("--scenario", "the live scenario (default paper-table4)")
      .list("--allow-host", "another Host name to accept (repeatable)")
      .list("--allow-origin", "another Origin, exactly scheme://host:port (repeatable)")
      .value("--stream-rate",
             "samples streamed per second, 1 to 100000 (default: every control sample)")
      .list("--foxglove-rate",
            "a Foxglove channel's rate, TOPIC=HZ of simulated time, 0.1 to 1000 (default 100; "
            "repeatable)")
      .value("--workers", "experiment workers, 0 to 256 (default 0: one per core)")
      .value("--web", "the dashboard's files (default: $AUVTUNE_WEB_DIR, else the installed ones)")
      .value("--config-dir", "the config folder")
      .value("--max-steps", "physics steps an experiment may take (default 2e7)")
      .value("--max-rows", "CSV rows an experiment may write (default 2e6)")
      .value("--max-data-bytes", "bytes the data folder may hold (default 20 GiB)")
      .value("--max-schedule-rows", "rows a live schedule may have (default 1000)")
      .value("--max-connections", "connections in all (default 256)")
      .value("--max-connections-per-address", "connections from one address (default 64)")
      .value("--request-timeout", "seconds a request's header and body may take (default 10)")
      .value("--auth-timeout", "seconds a WebSocket has to authenticate (default 5)");
  return {cmd, [flags] { return exit_code_of("error", [&] { return serve(flags->collect()); }); }};
}

}  // namespace auvtune::app
