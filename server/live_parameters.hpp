// The live parameters (issue 15): every gain the live run takes and its setpoint, named by
// config path, for the Foxglove endpoint's getParameters / setParameters and the set_parameters
// command. One place says which names exist, what type they have and how a set maps onto the
// gains and setpoint commands, so that the listing and the setting cannot disagree.
//
//   controllers.active             string, "pid" or "adaptive" (the config's `controller`)
//   controllers.pid.KEY            each key of the PID's gain object (PUT /api/gains/pid) but the
//   controllers.adaptive.KEY       derived "*_from" ones: number arrays as float64_array, numbers
//                                  as float64, strings and booleans as they are
//   setpoint.phi_deg|theta_deg|psi_deg|u
//                                  the live schedule's row in force now (PUT /api/setpoint; u in
//                                  m/s, the angles in degrees)
#pragma once

#include <optional>
#include <string>

#include "io/config_json.hpp"

namespace auvtune::server {

using io::Json;

// [{"name", "value", "type"?}] in the order above, from the live config snapshot
// (LiveSim::config_json(), with its "live" schedule) at simulated time t_s. "type" is "float64"
// or "float64_array" where the Foxglove protocol wants the hint, absent otherwise.
Json live_parameter_values(const Json& config, double t_s);

// A set of parameters {NAME: VALUE, ...} split by what applies them. Throws engine::ConfigError
// naming the parameter for an unknown name or a value of the wrong kind; the values' ranges are
// checked by the gains and setpoint readers (io/config_json.hpp) that the commands use.
struct ParameterPatch {
  std::optional<std::string> controller;  // "pid" | "adaptive"
  Json pid = Json::object();              // a partial gain object
  Json adaptive = Json::object();
  Json setpoint = Json::object();  // {phi_deg, theta_deg, psi_deg, u}, each optional
};
ParameterPatch parameter_patch(const Json& parameters);

}  // namespace auvtune::server
