#include "simulation.hpp"

#include "adaptive_controller.hpp"
#include "pid_controller.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace auvtune::engine {
namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;

Quat initial_quat(const ScenarioConfig& s) {
  const Vec3 e = s.initial.euler_deg * kDegToRad;
  return quat_from_euler_zyx(e[0], e[1], e[2]);
}
}  // namespace

RigidBodyState initial_state(const ScenarioConfig& s) {
  RigidBodyState x;
  x.p_N_m = s.initial.position_m;
  x.v_B_mps = s.initial.velocity_mps;
  x.q_NB = initial_quat(s);
  x.w_B_radps = s.initial.rates_radps;
  return x;
}

Simulation::Simulation(const Config& cfg)
    : cfg_(cfg),
      schedule_(cfg.scenario.schedule, cfg.scenario.smoothing, initial_quat(cfg.scenario)),
      controller_(make_controller(cfg.controller, cfg.controllers)),
      x_(initial_state(cfg.scenario)),
      control_ratio_(cfg.control_ratio()),
      steps_total_(std::lround(cfg.scenario.duration_s / cfg.physics.dt_s)) {
  if (cfg_.physics.contacts) tank_ = std::make_unique<TankContacts>(cfg_.tank, cfg_.vehicle);
}

void Simulation::switch_controller(ControllerKind kind) {
  controller_ = make_controller(kind, cfg_.controllers);
  cfg_.controller = kind;
}

void Simulation::set_pid_gains(const PidGains& g) {
  cfg_.controllers.pid = g;
  if (auto* pid = dynamic_cast<IntrinsicPid*>(controller_.get())) pid->set_gains(g);
}

void Simulation::set_adaptive_gains(const AdaptiveGains& g) {
  cfg_.controllers.adaptive = g;
  if (auto* ad = dynamic_cast<VehicleFixedAdaptive*>(controller_.get())) ad->set_gains(g);
}

void Simulation::replace_schedule(std::vector<ScheduleRow> rows, SmoothingConfig smoothing) {
  const double t0 = time_s();
  const Quat q_from = schedule_.at(t0).attitude.q_ND;
  for (auto& r : rows) r.t_s += t0;
  schedule_ = SetpointSchedule(std::move(rows), smoothing, q_from);
  cfg_.scenario.smoothing = smoothing;
}

const ControlSample* Simulation::step() {
  if (done()) return nullptr;
  const double dt = cfg_.physics.dt_s;
  const double t = step_ * dt;  // from the step count, never a running sum (MODEL.md)

  double depth = 0.0;
  if (tank_) depth = tank_->detect(x_, contact_set_, dt);
  max_penetration_m_ = std::max(max_penetration_m_, depth);
  if (depth > 0.0) ++contact_steps_;

  const ControlSample* produced = nullptr;
  if (step_ % control_ratio_ == 0) {
    const double dt_control = dt * control_ratio_;
    sample_.setpoint = schedule_.at(t);
    actuator_.tau_B_Nm = controller_->update(x_, sample_.setpoint.attitude, dt_control);
    actuator_.f_B_N = surge_force_B(cfg_.vehicle, sample_.setpoint.u_d_mps, x_.v_B_mps.x());
    sample_.step = step_;
    sample_.t_s = t;
    sample_.x = x_;
    sample_.tau_B_Nm = actuator_.tau_B_Nm;
    sample_.f_B_N = actuator_.f_B_N;
    sample_.euler_rad = euler_zyx_from_quat(x_.q_NB);
    sample_.euler_d_rad = sample_.setpoint.euler_d_rad;
    sample_.err_rad = geodesic_angle(x_.q_NB, sample_.setpoint.attitude.q_ND);
    sample_.contact = depth > 0.0;
    sample_.saturated = controller_->telemetry().saturated;
    produced = &sample_;
  }

  x_ = rk4_step(cfg_.vehicle, x_, actuator_, tank_ ? &contact_set_ : nullptr,
                cfg_.tank.contact, dt);
  ++step_;

  // Divergence (MODEL.md "Actuation and sampling"): detect and latch, never throw in the loop.
  const double w = x_.w_B_radps.norm(), v = x_.v_B_mps.norm();
  const bool finite = x_.p_N_m.allFinite() && x_.v_B_mps.allFinite() &&
                      x_.q_NB.coeffs().allFinite() && x_.w_B_radps.allFinite();
  if (!finite || w > cfg_.physics.max_rate_radps || v > cfg_.physics.max_speed_mps) {
    std::ostringstream msg;
    msg << "diverged at t = " << time_s() << " s: ";
    if (!finite) msg << "the state is not finite";
    else if (w > cfg_.physics.max_rate_radps)
      msg << "|w| = " << w << " rad/s exceeds physics.max_rate = " << cfg_.physics.max_rate_radps;
    else
      msg << "|v| = " << v << " m/s exceeds physics.max_speed = " << cfg_.physics.max_speed_mps;
    fault_ = msg.str();
  }
  return produced;
}

}  // namespace auvtune::engine
