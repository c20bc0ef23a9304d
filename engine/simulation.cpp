#include "simulation.hpp"

#include "adaptive_controller.hpp"
#include "pid_controller.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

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
  build_plant(x_);
}

void Simulation::build_plant(const RigidBodyState& x_seen_before) {
  const PlantConfig& p = cfg_.plant;
  const double dt = cfg_.physics.dt_s;
  plant_step_ = make_plant_step(cfg_.vehicle, &cfg_.plant);
  wave_stages_ = WaveStages(cfg_.plant.disturbance.wave, cfg_.physics.dt_s);
  plant_step_.wave_given = !wave_stages_.empty();
  // The box clips only when it is tighter than the controller's own saturation.
  plant_telemetry_ = p.physics_on() || p.sensors.enabled || p.thrusters() ||
                     p.actuators.torque_limit_Nm < cfg_.controllers.torque_limit_Nm;
  sample_.plant = PlantTelemetry{};
  current_ = p.current.enabled ? GaussMarkov3(p.current.gauss_markov, dt) : GaussMarkov3();
  disturbance_ = DisturbanceModel(p.disturbance, dt);
  sensors_.reset();
  if (p.sensors.enabled)
    sensors_ = std::make_unique<SensorModel>(p.sensors, x_seen_before, cfg_.control_period_s());
  thrusters_.reset();
  if (p.thrusters())
    thrusters_ = std::make_unique<ThrusterBank>(p.actuators.thrusters, cfg_.control_period_s());
}

void Simulation::set_plant(const PlantConfig& p) {
  cfg_.plant = p;
  build_plant(x_);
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

Simulation::LoopState Simulation::loop_state() const {
  LoopState s;
  s.step = step_;
  s.x = x_;
  s.controller = controller_->internal_state();
  if (thrusters_) s.thrust_N = thrusters_->thrust_N();
  if (sensors_) {
    s.delay_line = sensors_->delay_line();
    s.gyro_bias_B_radps = sensors_->gyro_bias_B_radps();
  }
  return s;
}

void Simulation::set_loop_state(const LoopState& s) {
  // Every size checked before anything is set: a refused state changes nothing.
  const LoopState now = loop_state();
  if (s.controller.size() != now.controller.size() || s.thrust_N.size() != now.thrust_N.size() ||
      s.delay_line.size() != now.delay_line.size())
    throw std::invalid_argument("a loop state of another configuration (" +
                                std::to_string(s.controller.size()) + " controller states, " +
                                std::to_string(s.thrust_N.size()) + " thrusters, " +
                                std::to_string(s.delay_line.size()) + " delayed samples)");
  controller_->set_internal_state(s.controller);
  if (thrusters_) thrusters_->set_thrust_N(s.thrust_N);
  if (sensors_) sensors_->set_delay_line(s.delay_line, s.gyro_bias_B_radps);
  step_ = s.step;
  x_ = s.x;
  fault_.reset();
}

void Simulation::set_torque_injection_B_Nm(const Vec3& d_B_Nm) {
  injection_B_Nm_ = d_B_Nm;
  injecting_ = !d_B_Nm.isZero(0.0);
}

Vec3 Simulation::torque_command_B_Nm() const {
  return thrusters_ ? controller_->telemetry().tau_unsat_B_Nm : sample_.tau_B_Nm;
}

const ControlSample* Simulation::step() {
  if (done()) return nullptr;
  const double dt = cfg_.physics.dt_s;
  const double t = step_ * dt;  // from the step count, never a running sum (MODEL.md)

  double depth = 0.0;
  if (tank_) depth = tank_->detect(x_, contact_set_, dt);
  max_penetration_m_ = std::max(max_penetration_m_, depth);
  if (depth > 0.0) ++contact_steps_;

  if (plant_step_.plant) {
    // PLANT.md 3, 4: the current and the held part of the disturbance at this step's start, for
    // the step and for the sample's telemetry.
    plant_step_.t0_s = t;
    plant_step_.v_c_N_mps = cfg_.plant.current.velocity_ned_mps + current_.value();
    plant_step_.tau_held_B_Nm = disturbance_.held_B_Nm(t);
    if (!wave_stages_.empty()) wave_stages_.at(t, plant_step_.tau_wave_B_Nm);
  }

  const ControlSample* produced = nullptr;
  if (step_ % control_ratio_ == 0) {
    const double dt_control = dt * control_ratio_;
    sample_.setpoint = schedule_.at(t);
    // PLANT.md 5: with sensors on, the controller sees the measured state, not the true one.
    const RigidBodyState& seen = sensors_ ? sensors_->sample(x_) : x_;
    const Vec3 tau_ctrl = controller_->update(seen, sample_.setpoint.attitude, dt_control);
    const Vec3 f_surge = surge_force_B(cfg_.vehicle, sample_.setpoint.u_d_mps, seen.v_B_mps.x());
    if (!plant_telemetry_) {
      // MODEL.md's plant: the torque box at the controller's own limit, nothing to record.
      actuator_.tau_B_Nm = tau_ctrl;
      if (injecting_) actuator_.tau_B_Nm += injection_B_Nm_;
      actuator_.f_B_N = f_surge;
    } else {
      PlantTelemetry& pt = sample_.plant;
      if (thrusters_) {
        // PLANT.md 6: the demanded wrench is the surge force and the torque before any clipping.
        pt.tau_demanded_B_Nm = controller_->telemetry().tau_unsat_B_Nm;
        if (injecting_) pt.tau_demanded_B_Nm += injection_B_Nm_;
        Wrench6 w_d;
        w_d << f_surge, pt.tau_demanded_B_Nm;
        const Wrench6 w = thrusters_->update(w_d);
        actuator_.f_B_N = w.head<3>();
        actuator_.tau_B_Nm = w.tail<3>();
        const ThrustVector& f = thrusters_->thrust_N();
        for (int i = 0; i < thrusters_->size(); ++i) pt.thrust_N[i] = f[i];
        pt.at_limit_mask = thrusters_->at_limit_mask();
      } else {
        // The torque box: the controller's torque clipped per axis.
        pt.tau_demanded_B_Nm = tau_ctrl;
        if (injecting_) pt.tau_demanded_B_Nm += injection_B_Nm_;
        actuator_.tau_B_Nm = saturate(pt.tau_demanded_B_Nm, cfg_.plant.actuators.torque_limit_Nm);
        actuator_.f_B_N = f_surge;
      }
      pt.tau_achieved_B_Nm = actuator_.tau_B_Nm;
      pt.f_achieved_B_N = actuator_.f_B_N;
      if (sensors_) pt.measured = seen;  // (its Euler angles only where a column is written)
      if (plant_step_.plant) {
        pt.tau_disturbance_B_Nm = plant_step_.tau_held_B_Nm;
        if (!cfg_.plant.disturbance.wave.empty())
          pt.tau_disturbance_B_Nm += plant_step_.tau_wave_B_Nm[0];
        pt.v_current_N_mps = plant_step_.v_c_N_mps;
      }
    }
    sample_.step = step_;
    sample_.t_s = t;
    sample_.x = x_;
    sample_.tau_B_Nm = tau_ctrl;
    sample_.f_B_N = f_surge;
    sample_.euler_rad = euler_zyx_from_quat(x_.q_NB);
    sample_.euler_d_rad = sample_.setpoint.euler_d_rad;
    sample_.err_rad = geodesic_angle(x_.q_NB, sample_.setpoint.attitude.q_ND);
    sample_.contact = depth > 0.0;
    sample_.saturated = controller_->telemetry().saturated;
    produced = &sample_;
  }

  if (plant_step_.plant) {
    x_ = rk4_step(cfg_.vehicle, x_, actuator_, tank_ ? &contact_set_ : nullptr,
                  cfg_.tank.contact, dt, plant_step_);
    current_.advance();
    disturbance_.advance();
  } else {
    x_ = rk4_step(cfg_.vehicle, x_, actuator_, tank_ ? &contact_set_ : nullptr,
                  cfg_.tank.contact, dt);
  }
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
