// `auvtune serve`: the live server.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "http_server.hpp"
#include "io/config_json.hpp"
#include "serve_command.hpp"

namespace auvtune::server {

int serve_command(const std::vector<std::string>& args) {
  ServerOptions o;
  o.config_dir = io::default_config_dir();
  // The dashboard's build output once it exists; until then the placeholder page.
  o.web_dir = std::filesystem::is_directory(AUVTUNE_WEB_DIR "/dist") ? AUVTUNE_WEB_DIR "/dist"
                                                                     : AUVTUNE_WEB_DIR "/placeholder";
  if (const char* home = std::getenv("AUVTUNE_DATA")) o.data_dir = home;
  try {
    for (size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      auto value = [&]() -> const std::string& {
        if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
        return args[++i];
      };
      auto number = [&](double lo, double hi, bool whole = false) {
        const std::string v = value();
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        char range[96];
        std::snprintf(range, sizeof range, "%s[%.15g, %.15g]", whole ? "a whole number in " : "", lo, hi);
        if (v.empty() || *end || !(x >= lo && x <= hi) || (whole && x != std::floor(x)))
          throw std::invalid_argument(a + " " + v + " is out of range; valid: " + range);
        return x;
      };
      auto integer = [&](double lo, double hi) { return number(lo, hi, true); };
      if (a == "--host") o.host = value();
      else if (a == "--port") o.port = static_cast<unsigned short>(integer(0, 65535));
      else if (a == "--data") o.data_dir = value();
      else if (a == "--scenario") o.scenario = value();
      else if (a == "--allow-host") o.allow_hosts.push_back(value());
      else if (a == "--allow-origin") o.allow_origins.push_back(value());
      else if (a == "--stream-rate") o.stream_rate_hz = number(1, 100000);
      else if (a == "--workers") o.workers = static_cast<int>(integer(0, 256));
      else if (a == "--max-steps") o.experiment_limits.max_steps = integer(1, 1e12);
      else if (a == "--max-rows") o.experiment_limits.max_rows = integer(1, 1e12);
      else if (a == "--max-data-bytes") o.experiment_limits.max_data_bytes = integer(1, 1e15);
      else if (a == "--max-schedule-rows") o.max_schedule_rows = static_cast<size_t>(integer(1, 1e6));
      else if (a == "--max-connections") o.max_connections = static_cast<size_t>(integer(1, 65536));
      else if (a == "--request-timeout") o.request_timeout_s = number(0.1, 600);
      else if (a == "--auth-timeout") o.ws_auth_timeout_s = number(0.1, 600);
      else if (a == "--max-connections-per-address")
        o.max_connections_per_address = static_cast<size_t>(integer(1, 65536));
      else if (a == "--web") o.web_dir = value();
      else if (a == "--config-dir") o.config_dir = value();
      else throw std::invalid_argument("unknown option '" + a + "'");
    }
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "usage error: %s (auvtune --help shows the usage)\n", e.what());
    return 2;
  }
  try {
    Server server(o);
    std::printf("auvtune: serving http://%s:%u (data in %s)\n",
                o.host.find(':') != std::string::npos ? ("[" + o.host + "]").c_str() : o.host.c_str(),
                server.port(), o.data_dir.c_str());
    std::fflush(stdout);
    server.run();
  } catch (const engine::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace auvtune::server
