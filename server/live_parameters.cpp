#include "live_parameters.hpp"

#include <algorithm>
#include <array>

namespace auvtune::server {
namespace {

constexpr std::array<const char*, 4> kSetpointKeys = {"phi_deg", "theta_deg", "psi_deg", "u"};
constexpr const char* kValidNames =
    "valid: controllers.active, controllers.pid.KEY, controllers.adaptive.KEY (the keys of GET "
    "/api/config's controllers.pid and controllers.adaptive but *_from), setpoint.phi_deg, "
    "setpoint.theta_deg, setpoint.psi_deg, setpoint.u";

[[noreturn]] void refuse(const std::string& field, const std::string& message) {
  throw engine::ConfigError(field, "config error: " + field + " " + message);
}

bool derived(const std::string& key) { return key.size() > 5 && key.ends_with("_from"); }

Json parameter(const std::string& name, const Json& value) {
  Json p = {{"name", name}, {"value", value}};
  if (value.is_number()) {
    p["type"] = "float64";
  } else if (value.is_array() && !value.empty() &&
             std::all_of(value.begin(), value.end(), [](const Json& v) { return v.is_number(); })) {
    p["type"] = "float64_array";
  }
  return p;
}

}  // namespace

Json live_parameter_values(const Json& config, double t_s) {
  Json out = Json::array();
  out.push_back(parameter("controllers.active", config.value("controller", "pid")));
  for (const char* c : {"pid", "adaptive"}) {
    const Json& gains = config["controllers"][c];
    for (const auto& [key, value] : gains.items())
      if (!derived(key))
        out.push_back(parameter(std::string("controllers.") + c + "." + key, value));
  }
  // The row in force: the last whose start (relative to schedule_start_s) is not after t_s.
  const Json& live = config["live"];
  const Json& rows = live["schedule"];
  if (rows.is_array() && !rows.empty()) {
    const double start = live.value("schedule_start_s", 0.0);
    const Json* row = &rows[0];
    for (const Json& r : rows)
      if (start + r.value("t", 0.0) <= t_s + 1e-9) row = &r;
    for (const char* k : kSetpointKeys)
      out.push_back(parameter(std::string("setpoint.") + k, (*row)[k]));
  }
  return out;
}

ParameterPatch parameter_patch(const Json& parameters) {
  if (!parameters.is_object() || parameters.empty())
    refuse("parameters", "is not a non-empty object {NAME: VALUE}; " + std::string(kValidNames));
  ParameterPatch p;
  for (const auto& [name, value] : parameters.items()) {
    if (name == "controllers.active") {
      if (value != "pid" && value != "adaptive")
        refuse(name, "= " + value.dump() + " is not a controller; valid: pid, adaptive");
      p.controller = value.get<std::string>();
      continue;
    }
    bool known = false;
    for (const auto& [prefix, patch] :
         {std::pair<std::string, Json*>{"controllers.pid.", &p.pid},
          std::pair<std::string, Json*>{"controllers.adaptive.", &p.adaptive}}) {
      if (name.rfind(prefix, 0) == 0 && name.size() > prefix.size() && !derived(name)) {
        (*patch)[name.substr(prefix.size())] = value;
        known = true;
      }
    }
    if (name.rfind("setpoint.", 0) == 0) {
      const std::string key = name.substr(9);
      if (std::find(kSetpointKeys.begin(), kSetpointKeys.end(), key) != kSetpointKeys.end()) {
        p.setpoint[key] = value;
        known = true;
      }
    }
    if (!known) refuse(name, "is not a live parameter; " + std::string(kValidNames));
  }
  return p;
}

}  // namespace auvtune::server
