#include "operating_point.hpp"

#include <Eigen/QR>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "runner.hpp"

namespace auvtune::studies::analysis {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// A trim is an equilibrium when one period moves no coordinate by more than this (rad, rad/s,
// m/s, N): rounding in the step is near 1e-16, a slow drift of 1e-9 rad/s per ms is 1e-12.
constexpr double kEquilibrium = 1e-10;

Vec3 degrees(const Vec3& rad) { return rad * kRadToDeg; }

// A coordinate that acts on nothing but itself: the PID's integrator of an axis with k_i = 0
// still integrates the error, and drifts at an equilibrium of everything else.
bool inert(const LinearLoop& l, Eigen::Index j) {
  Eigen::VectorXd others = l.A.col(j);
  others[j] = 0.0;  // its own dynamics do not matter
  return others.cwiseAbs().maxCoeff() < 1e-12 && l.C.col(j).cwiseAbs().maxCoeff() < 1e-12;
}

// max |F(0) - 0| over the coordinates that are not inert.
double equilibrium_residual(const LinearLoop& l) {
  double r = 0.0;
  for (Eigen::Index j = 0; j < l.drift.size(); ++j)
    if (!inert(l, j)) r = std::max(r, std::abs(l.drift[j]));
  return r;
}

}  // namespace

Config analysis_config(const Config& user, const OperatingPointSpec& spec, std::vector<std::string>& notes) {
  Config c = user;
  if (c.physics.contacts) {
    c.physics.contacts = false;
    notes.push_back("contacts off: the loop is linearised away from the tank walls");
  }
  PlantConfig& p = c.plant;
  if (p.current.gauss_markov.sigma > 0.0 || p.disturbance.random.sigma > 0.0 ||
      (p.sensors.enabled && (p.sensors.gyro_sigma_radps > 0.0 || p.sensors.attitude_sigma_rad > 0.0 ||
                             p.sensors.gyro_bias_walk_radps_sqrt_s > 0.0))) {
    notes.push_back("random processes and sensor noise at zero (the deterministic loop is linearised)");
  }
  p.current.gauss_markov.sigma = 0.0;
  p.disturbance.random.sigma = 0.0;
  p.sensors.gyro_sigma_radps = 0.0;
  p.sensors.attitude_sigma_rad = 0.0;
  p.sensors.gyro_bias_walk_radps_sqrt_s = 0.0;
  if (!p.disturbance.wave.empty()) {
    p.disturbance.wave.clear();
    notes.push_back("the disturbance waves left out: a time-varying input, not part of the operating point");
  }
  if (c.controller == ControllerKind::kAdaptive && !spec.estimates_live) {
    c.controllers.adaptive.gamma.setZero();
    c.controllers.adaptive.restoring_gamma = 0.0;
  }
  if (!spec.at_s) {
    const Vec3 att = spec.attitude_deg.value_or(Vec3::Zero());
    c.scenario.name += spec.state ? " (given state)" : " (trim)";
    c.scenario.initial.euler_deg = att;
    c.scenario.initial.velocity_mps = Vec3(spec.speed_mps, 0.0, 0.0);
    c.scenario.initial.rates_radps.setZero();
    c.scenario.schedule = {ScheduleRow{0.0, spec.speed_mps, att.x(), att.y(), att.z()}};
    c.scenario.smoothing.enabled = false;
  }
  // The analysis steps from the operating point for as long as a frequency response needs.
  c.scenario.duration_s = 1e9;
  return c;
}

LoopCoordinates coordinates_at(const OperatingPoint& op, const Config& cfg, bool estimates_live) {
  return LoopCoordinates(op.state, cfg.controller,
                         controller_coordinates(cfg.controller, estimates_live,
                                                cfg.controllers.adaptive.restoring_term));
}

namespace {

// Gauss-Newton on r(z) = F(z) - z over the free coordinates; returns the solution's residual.
double solve_fixed_point(Simulation& sim, OperatingPoint& op, const Config& cfg, bool estimates_live,
                         bool attitude_free) {
  double residual = 0.0;
  for (int iter = 0; iter < 20; ++iter) {
    const LoopCoordinates coords = coordinates_at(op, cfg, estimates_live);
    const LoopMap map(sim, coords);
    const LinearLoop l = linearize(map, cfg.control_period_s());
    residual = equilibrium_residual(l);
    if (residual < kEquilibrium) break;
    std::vector<int> free;
    for (int k = 0; k < coords.size(); ++k) {
      const StateLabel& s = coords.labels()[k];
      const bool present_attitude = s.kind == StateKind::kAngle && s.delay == 0;
      if (s.kind == StateKind::kEstimate) continue;  // Theta-hat stays as given
      if (present_attitude && !attitude_free) continue;
      free.push_back(k);
    }
    Eigen::MatrixXd J(coords.size(), free.size());
    for (size_t j = 0; j < free.size(); ++j) {
      J.col(j) = l.A.col(free[j]);
      J(free[j], j) -= 1.0;
    }
    Eigen::VectorXd target = -l.drift;
    for (int k = 0; k < coords.size(); ++k)
      if (inert(l, k)) target[k] = 0.0;
    const Eigen::VectorXd dz_free = J.colPivHouseholderQr().solve(target);
    Eigen::VectorXd dz = Eigen::VectorXd::Zero(coords.size());
    for (size_t j = 0; j < free.size(); ++j) dz[free[j]] = dz_free[j];
    LoopState next = coords.at(dz);
    next.step = op.state.step;
    op.state = next;
  }
  return residual;
}

}  // namespace

OperatingPoint operating_point(const Config& user, const OperatingPointSpec& spec, Simulation& sim,
                               std::vector<std::string> notes) {
  OperatingPoint op;
  const Config& cfg = sim.config();
  const int ratio = cfg.control_ratio();
  if (spec.at_s) {
    const double T_c = cfg.control_period_s();
    const double T = *spec.at_s;
    if (!(std::isfinite(T) && T >= 0.0 && T <= user.scenario.duration_s))
      throw ConfigError("--at", "--at " + std::to_string(T) + " is outside the scenario; valid: [0, " +
                                    std::to_string(user.scenario.duration_s) + "] s");
    const long samples = std::lround(T / T_c);
    Simulation run(user);
    while (run.steps_done() < samples * ratio && !run.done()) run.step();
    if (run.fault())
      throw ConfigError("--at", "the run stopped before --at " + std::to_string(T) + " s: " + *run.fault());
    op.kind = "run";
    op.t_s = samples * T_c;
    op.state = run.loop_state();
    if (samples * T_c != T) notes.push_back("--at rounded to the control sample at " + std::to_string(op.t_s) + " s");
    sim.set_loop_state(op.state);
    const SetpointSample sp = sim.schedule().at(op.t_s);
    op.setpoint_deg = degrees(sp.euler_d_rad);
    op.speed_mps = sp.u_d_mps;
    const LinearLoop l = linearize(LoopMap(sim, coordinates_at(op, cfg, spec.estimates_live)), T_c);
    op.residual = equilibrium_residual(l);
  } else if (spec.state) {
    op.kind = "given";
    op.state = *spec.state;
    op.state.step = 0;  // the analysis config's schedule holds the setpoint from t = 0
    const LoopState fresh = sim.loop_state();
    if (op.state.controller.size() != fresh.controller.size()) {
      op.state.controller = fresh.controller;
      notes.push_back(std::string("the ") + to_string(cfg.controller) + " controller starts from reset at this state");
    }
    if (op.state.thrust_N.size() != fresh.thrust_N.size() || op.state.delay_line.size() != fresh.delay_line.size())
      throw ConfigError("state", "the state given comes from another plant (thrusters or sensor delay differ)");
    op.setpoint_deg = spec.attitude_deg.value_or(Vec3::Zero());
    op.speed_mps = spec.speed_mps;
    const LinearLoop l = linearize(LoopMap(sim, coordinates_at(op, cfg, spec.estimates_live)), cfg.control_period_s());
    op.residual = equilibrium_residual(l);
  } else {
    op.kind = "trim";
    op.state = sim.loop_state();
    op.setpoint_deg = spec.attitude_deg.value_or(Vec3::Zero());
    op.speed_mps = spec.speed_mps;
    op.residual = solve_fixed_point(sim, op, cfg, spec.estimates_live, false);
    if (op.residual >= kEquilibrium) {
      OperatingPoint freed = op;
      freed.residual = solve_fixed_point(sim, freed, cfg, spec.estimates_live, true);
      if (freed.residual < op.residual) {
        freed.notes.push_back("the controller cannot hold the attitude asked (no integral action against a "
                              "steady moment): the trim is where it settles");
        op = freed;
      }
    }
  }
  op.attitude_deg = degrees(engine::euler_zyx_from_quat(op.state.x.q_NB));
  op.equilibrium = op.residual < kEquilibrium;
  if (!op.equilibrium) {
    char moved[32];
    std::snprintf(moved, sizeof moved, "%.2g", op.residual);
    notes.push_back(std::string("not an equilibrium: the state moves by up to ") + moved +
                    " per control period; the linearisation holds along the motion for a short time only");
  }
  op.notes.insert(op.notes.begin(), notes.begin(), notes.end());
  return op;
}

}  // namespace auvtune::studies::analysis
