#include "config.hpp"

#include <cmath>

namespace auvtune::engine {

std::vector<ScheduleRow> paper_table4_schedule() {
  // Table 4: (t_start, u_d, phi_d, theta_d, psi_d), 5 s per row.
  return {{0, 0.4, 0, 0, 0},    {5, 0.4, 0, -20, 20},  {10, 0.4, 0, -40, 30},
          {15, 0.4, 0, -10, 10}, {20, 0.4, 0, 10, -5},  {25, 0.4, 0, 45, -20},
          {30, 0.4, 0, 60, -35}, {35, 0.4, 0, 50, -25}, {40, 0.4, 0, 35, -15},
          {45, 0.4, 0, 20, 0}};
}

int Config::control_ratio() const {
  return static_cast<int>(std::lround(1.0 / (controllers.rate_hz * physics.dt_s)));
}

void apply_vehicle_defaults(Config& c) {
  if (c.controllers.pid.inertia_estimate_from == ValueSource::kVehicle)
    c.controllers.pid.inertia_estimate_kgm2 = inertia_estimate_of(c.vehicle);
  if (c.controllers.adaptive.theta_max_from == ValueSource::kVehicle)
    c.controllers.adaptive.theta_max = theta_max_of(c.vehicle);
  if (c.controllers.pid.buoyancy_estimate_from == ValueSource::kVehicle)
    c.controllers.pid.buoyancy_estimate_N = weight_of(c.vehicle);
  if (c.plant.hydrostatics.buoyancy_from == ValueSource::kVehicle)
    c.plant.hydrostatics.buoyancy_N = weight_of(c.vehicle);
}

std::vector<Thruster> default_thruster_layout() {
  // PLANT.md 6: bow pair at x = +0.18, stern pair at x = -0.18, y = +-0.15 (starboard +), vectored
  // at 45 degrees so that each pair's side forces cancel in surge; vertical pair at x = +-0.16
  // pointing down (+z body). f in [-40, 50] N, T = 0.05 s.
  const double c = std::sqrt(0.5);
  auto t = [](Vec3 r, Vec3 d) {
    Thruster th;
    th.position_m = r;
    th.direction = d;
    return th;
  };
  return {t({0.18, 0.15, 0}, {c, -c, 0}),  t({0.18, -0.15, 0}, {c, c, 0}),
          t({-0.18, 0.15, 0}, {c, c, 0}),  t({-0.18, -0.15, 0}, {c, -c, 0}),
          t({0.16, 0, 0}, {0, 0, 1}),      t({-0.16, 0, 0}, {0, 0, 1})};
}

const char* to_string(ActuatorModel m) {
  return m == ActuatorModel::kTorqueBox ? "torque_box" : "thrusters";
}

const char* to_string(ScenarioEnd e) {
  return e == ScenarioEnd::kHold ? "hold" : e == ScenarioEnd::kPause ? "pause" : "loop";
}
const char* to_string(ControllerKind k) { return k == ControllerKind::kPid ? "pid" : "adaptive"; }
const char* to_string(ErrorFrame f) { return f == ErrorFrame::kBody ? "body" : "ned"; }
const char* to_string(Regressor r) {
  return r == Regressor::kReference ? "reference" : "desired";
}

}  // namespace auvtune::engine
