#include "analysis_request.hpp"

#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include "experiment_request.hpp"

namespace auvtune::server {
namespace {

namespace an = studies::analysis;

// The query keys, in the order the messages list them.
const char* const kKeys[] = {"controller", "theta", "sim", "at", "attitude", "speed"};
constexpr double kMaxSpeed_mps = 5.0;  // as `auvtune analyze --speed`

// A whole decimal number ("1e3", "-0.5"), or nullopt: "", "1,5", "nan", "inf" and trailing text
// are not numbers here.
std::optional<double> number_of(const std::string& text) {
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0]))) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

// "R,P,Y" in degrees with the ranges of `auvtune analyze --attitude-deg`: a trim's pitch stays
// off +-90 deg, where the Euler angles are singular.
engine::Vec3 attitude_of(const std::string& text) {
  std::vector<std::optional<double>> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) v.push_back(number_of(item));
  const bool three = v.size() == 3 && !text.empty() && text.back() != ',';
  const char* range = "; valid: three finite numbers ROLL,PITCH,YAW in degrees, roll and yaw in [-180, 180], "
                      "pitch in (-90, 90)";
  if (!three || !v[0] || !v[1] || !v[2]) request_error("attitude", "= \"" + text + "\" is not three numbers" + range);
  const engine::Vec3 a(*v[0], *v[1], *v[2]);
  if (std::abs(a.x()) > 180.0 || std::abs(a.y()) >= 90.0 || std::abs(a.z()) > 180.0)
    request_error("attitude", "= \"" + text + "\" is out of range" + range);
  return a;
}

// The word `value` of `key` among `valid` ("pid, adaptive"), as its index.
size_t choice_of(const std::string& key, const std::string& value, std::initializer_list<const char*> valid) {
  size_t i = 0;
  std::string list;
  for (const char* v : valid) {
    if (value == v) return i;
    list += (list.empty() ? "" : ", ") + std::string(v);
    ++i;
  }
  request_error(key, "= \"" + value + "\" is not one of the values; valid: " + list);
}

}  // namespace

AnalysisQuery parse_analysis_query(const std::vector<std::pair<std::string, std::string>>& pairs) {
  AnalysisQuery q;
  std::set<std::string> seen;
  std::optional<std::string> at;
  for (const auto& [key, value] : pairs) {
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys)) {
      std::string valid;
      for (const char* k : kKeys) valid += (valid.empty() ? "" : ", ") + std::string(k);
      request_error(key, "is not a query parameter of /api/analysis; valid: " + valid);
    }
    // Twice would leave the reader guessing which one counted.
    if (!seen.insert(key).second) request_error(key, "is given twice; valid: once");
    if (key == "controller") {
      q.controller = choice_of(key, value, {"pid", "adaptive"}) == 0 ? engine::ControllerKind::kPid
                                                                     : engine::ControllerKind::kAdaptive;
    } else if (key == "theta") {
      q.estimates_live = choice_of(key, value, {"live", "frozen"}) == 0;
    } else if (key == "sim") {
      q.simulate = choice_of(key, value, {"0", "1"}) == 1;
    } else if (key == "at") {
      q.at_trim = choice_of(key, value, {"live", "trim"}) == 1;
      at = value;
    } else if (key == "attitude") {
      q.attitude_deg = attitude_of(value);
    } else if (key == "speed") {
      const auto u = number_of(value);
      if (!u || std::abs(*u) > kMaxSpeed_mps)
        request_error(key, "= \"" + value + "\" is out of range; valid: a number in [-5, 5] m/s");
      q.speed_mps = *u;
    }
  }
  // The live operating point holds the live setpoint: a trim's attitude there would be ignored.
  if (!q.at_trim && (seen.count("attitude") || seen.count("speed"))) {
    const std::string k = seen.count("attitude") ? "attitude" : "speed";
    request_error(k, "belongs to a trim; valid: with at=trim (at=" + at.value_or("live") +
                         " analyses the live state at the setpoint it holds)");
  }
  return q;
}

an::AnalysisSpec analysis_spec(const AnalysisQuery& q, const LoopSnapshot& snap) {
  an::AnalysisSpec spec;
  spec.config = snap.config;
  if (q.controller) spec.config.controller = *q.controller;
  spec.simulate = q.simulate;
  spec.op.estimates_live = q.estimates_live;
  if (q.at_trim) {
    spec.op.attitude_deg = q.attitude_deg;
    spec.op.speed_mps = q.speed_mps;
  } else {
    spec.op.state = snap.state;
    spec.op.attitude_deg = snap.setpoint_deg;
    spec.op.speed_mps = snap.speed_mps;
  }
  return spec;
}

io::Json run_analysis(const AnalysisQuery& q, const LoopSnapshot& snap) {
  an::AnalysisSpec spec = analysis_spec(q, snap);
  an::AnalysisResult r;
  try {
    r = an::analyze(spec);
  } catch (const engine::ConfigError& e) {
    // The library speaks in the command line's flags; the client sent query keys.
    std::string field = e.field(), msg = e.what();
    const std::pair<const char*, const char*> names[] = {{"--attitude-deg", "attitude"}, {"--speed", "speed"}};
    for (const auto& [flag, key] : names) {
      if (field == flag) field = key;
      for (size_t at = msg.find(flag); at != std::string::npos; at = msg.find(flag)) msg.replace(at, std::string(flag).size(), key);
    }
    throw engine::ConfigError(field, msg);
  }
  io::Json j = an::to_json(r);
  const engine::Config& c = spec.config;
  j["gains"] = c.controller == engine::ControllerKind::kPid ? io::to_json(c.controllers.pid)
                                                           : io::to_json(c.controllers.adaptive);
  j["live"] = {{"t_s", snap.t_s}, {"controller", engine::to_string(snap.config.controller)}};
  return j;
}

}  // namespace auvtune::server
