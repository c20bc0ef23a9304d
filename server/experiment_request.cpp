#include "experiment_request.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace auvtune::server {
namespace fs = std::filesystem;
using engine::ConfigError;
using Json = io::Json;

namespace {
constexpr double kDefaultTimeseriesHz = 100.0;

std::string show(const Json& v) {
  std::string s = v.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}
}  // namespace

std::string fmt_num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", x);
  return buf;
}

[[noreturn]] void request_error(const std::string& field, const std::string& what) {
  throw ConfigError(field, "config error: " + field + " " + what);
}

namespace {


// Parsed JSON cannot hold NaN or infinity, but a body built in code can, and dump() would turn
// them into null, so the client would be told "not a number" for the wrong reason.
// `path` is the config path; the error's field is "overrides." + path, its message names the
// config path as the engine's own messages do.
void check_finite(const Json& v, const std::string& path) {
  if (v.is_number_float() && !std::isfinite(v.get<double>())) {
    throw ConfigError("overrides." + path, "config error: " + path + " = " +
                                               fmt_num(v.get<double>()) +
                                               " is not a finite number; valid: a finite number");
  } else if (v.is_array()) {
    for (size_t i = 0; i < v.size(); ++i) check_finite(v[i], path + "[" + std::to_string(i) + "]");
  } else if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) check_finite(it.value(), path + "." + it.key());
  }
}


// The engine's messages speak of --set (the CLI's flag); here the same text came from
// "overrides".
std::string as_override_message(std::string msg) {
  const std::string from = " in --set", to = " in overrides";
  for (size_t pos = msg.find(from); pos != std::string::npos; pos = msg.find(from, pos + to.size()))
    msg.replace(pos, from.size(), to);
  return msg;
}

// Finds the scenario file by listing the folder, so the path opened comes from the directory
// listing, never from the client's string (which could be "../../etc/passwd").
std::optional<fs::path> find_scenario(const fs::path& dir, const std::string& name,
                                      std::string* available) {
  std::vector<std::string> names;
  std::optional<fs::path> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() != ".json" || !it->is_regular_file(ec)) continue;
    const std::string stem = it->path().stem().string();
    names.push_back(stem);
    if (stem == name) found = it->path();
  }
  std::sort(names.begin(), names.end());
  for (const auto& n : names) *available += (available->empty() ? "" : ", ") + n;
  return found;
}


// A run's cost against the server's limits: its physics steps and its CSV rows.
// The field named is the override that made the run long, if one did, as for any config error.
void check_limits(ExperimentRequest& p, const ExperimentLimits& lim, const std::vector<std::string>& override_paths) {
  auto field = [&](std::initializer_list<const char*> paths) {
    for (const char* f : paths)
      for (const auto& o : override_paths)
        if (io::config_paths_overlap(f, o)) return "overrides." + std::string(f);
    return std::string(*paths.begin());
  };
  const double duration_s = p.cfg.scenario.duration_s;
  const double steps = std::ceil(duration_s / p.cfg.physics.dt_s - 1e-9);
  if (steps > lim.max_steps) {
    throw ConfigError(field({"scenario.duration", "physics.dt"}),
                      "config error: scenario.duration = " + fmt_num(duration_s) + " s at physics.dt = " +
                          fmt_num(p.cfg.physics.dt_s) + " s is " + fmt_num(steps) + " steps; valid: at most " +
                          fmt_num(lim.max_steps) + " steps per run (this server's --max-steps)");
  }
  const double samples = std::ceil(duration_s / p.cfg.control_period_s() - 1e-9);
  const double rows = std::ceil(samples / static_cast<double>(p.every));
  if (rows > lim.max_rows) {
    request_error("timeseries_rate_hz",
         "= " + fmt_num(p.rate_hz) + " Hz over " + fmt_num(duration_s) + " s is " + fmt_num(rows) +
             " CSV rows; valid: at most " + fmt_num(lim.max_rows) +
             " rows per run (this server's --max-rows): a lower rate or a shorter scenario.duration");
  }
  p.csv_bytes = (rows + 1.0) * ExperimentLimits::kCsvRowBytes;
  p.mcap_bytes = rows * ExperimentLimits::kMcapRowBytes + ExperimentLimits::kMcapFixedBytes;
}

}  // namespace


// All of submit's validation: nothing is written until this has returned.
ExperimentRequest prepare_experiment(const Json& body, const std::string& config_dir, const ExperimentLimits& limits) {
  if (!body.is_object()) {
    throw ConfigError(
        "", "config error: the experiment request = " + show(body) + " is not a JSON object");
  }
  static const std::vector<std::string> kKeys = {"scenario", "controller", "overrides",
                                                 "timeseries_rate_hz"};
  for (auto it = body.begin(); it != body.end(); ++it) {
    if (std::find(kKeys.begin(), kKeys.end(), it.key()) == kKeys.end()) {
      request_error(it.key(),
           "is an unknown key of the experiment request; valid keys: scenario, "
           "controller, overrides, timeseries_rate_hz");
    }
  }
  ExperimentRequest p;
  if (!body.contains("scenario")) request_error("scenario", "is missing; valid: a scenario name");
  const Json& scen = body["scenario"];
  std::string available;
  const fs::path scenarios_dir = fs::path(config_dir) / "scenarios";
  std::optional<fs::path> scenario_file;
  if (scen.is_string())
    scenario_file = find_scenario(scenarios_dir, scen.get<std::string>(), &available);
  if (!scenario_file) {
    if (available.empty()) find_scenario(scenarios_dir, "", &available);
    request_error("scenario", "= " + show(scen) + " is not a scenario; valid: one of " + available);
  }
  p.scenario = scen.get<std::string>();

  std::optional<std::string> controller;
  if (body.contains("controller")) {
    const Json& c = body["controller"];
    if (!c.is_string() || (c.get<std::string>() != "pid" && c.get<std::string>() != "adaptive"))
      request_error("controller", "= " + show(c) + " is not a controller; valid: pid, adaptive");
    controller = c.get<std::string>();
  }

  // A path to a file (it holds '/'), so load_config_json takes it as it is.
  io::LoadRequest req{config_dir, scenario_file->string(), {}};
  Json doc = io::load_config_json(req);

  std::vector<std::string> override_paths;
  if (body.contains("overrides")) {
    const Json& ov = body["overrides"];
    if (!ov.is_object())
      request_error("overrides", "= " + show(ov) + " is not an object; valid: {\"PATH\": VALUE, ...}");
    for (auto it = ov.begin(); it != ov.end(); ++it) {
      const std::string& path = it.key();
      const std::string field = "overrides." + path;
      // apply_set splits "PATH=VALUE" at the first '=': a key holding one would be misread.
      if (path.empty() || path.find('=') != std::string::npos)
        request_error(field, "is not a config path; valid: e.g. controllers.pid.kp");
      check_finite(it.value(), path);
      try {
        io::apply_set(doc, path + "=" + it.value().dump());
      } catch (const ConfigError& e) {
        throw ConfigError("overrides." + e.field(), as_override_message(e.what()));
      }
      override_paths.push_back(io::normalize_config_path(path));
    }
  }
  // Last, as `auvtune run --controller` does: the most specific thing the client said.
  if (controller) doc["controller"] = *controller;

  try {
    p.cfg = io::config_from_json(doc);
  } catch (const ConfigError& e) {
    // A value an override put there is the client's field; anything else (a cross-field check
    // such as the control rate against physics.dt) keeps the engine's name.
    const std::string f = io::normalize_config_path(e.field());
    for (const auto& o : override_paths) {
      if (io::config_paths_overlap(f, o)) throw ConfigError("overrides." + e.field(), e.what());
    }
    throw;
  }

  const double control_hz = 1.0 / p.cfg.control_period_s();
  const std::string valid =
      "; valid: (0, " + fmt_num(control_hz) + "] Hz, the control rate divided by a whole number";
  if (body.contains("timeseries_rate_hz")) {
    const Json& v = body["timeseries_rate_hz"];
    if (!v.is_number()) request_error("timeseries_rate_hz", "= " + show(v) + " is not a number" + valid);
    const double hz = v.get<double>();
    if (!std::isfinite(hz))
      request_error("timeseries_rate_hz", "= " + fmt_num(hz) + " is not a finite number" + valid);
    if (!(hz > 0.0 && hz <= control_hz * (1.0 + 1e-12)))
      request_error("timeseries_rate_hz", "= " + fmt_num(hz) + " is out of range" + valid);
    const double ratio = control_hz / hz;
    const long n = std::lround(ratio);
    if (n < 1 || std::abs(ratio - static_cast<double>(n)) > 1e-9 * ratio)
      request_error("timeseries_rate_hz", "= " + fmt_num(hz) + " does not divide the control rate" + valid);
    p.every = n;
  } else {
    // The default must not refuse a config whose control rate 100 Hz does not divide (250 Hz):
    // take the largest rate not above 100 Hz that does.
    p.every = std::max(1L, static_cast<long>(std::ceil(control_hz / kDefaultTimeseriesHz - 1e-9)));
  }
  p.rate_hz = control_hz / static_cast<double>(p.every);
  check_limits(p, limits, override_paths);
  // Formatted only now that it is known to be a request: pretty-printing an arbitrary body costs
  // time and memory quadratic in its depth (13 s and 1.9 GB for a 50 KB nested one).
  try {
    p.request_text = body.dump(2) + "\n";
  } catch (const Json::exception&) {
    throw ConfigError("", "config error: the experiment request holds a string that is not UTF-8");
  }
  return p;
}

}  // namespace auvtune::server
