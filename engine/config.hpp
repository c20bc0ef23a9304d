// Plain configuration structs: every field has its default inline, with unit and valid range in
// the schema below (one place, as PX4's parameter files do). JSON keys drop the SI unit suffix
// that the C++ names carry; non-SI units (degrees) keep it in the key too.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "plant_config.hpp"
#include "so3.hpp"

namespace auvtune::engine {

using Vec6 = Eigen::Matrix<double, 6, 1>;

enum class ControllerKind { kPid, kAdaptive };
// MODEL.md (34): body = vee(E - E^T) (default); ned = the printed vee(R R_d^T - R_d R^T).
enum class ErrorFrame { kBody, kNed };
// MODEL.md (39): reference = Slotine-Li reference rate w_r (default); desired = printed p_d, q_d, r_d.
enum class Regressor { kReference, kDesired };

struct VehicleConfig {
  double mass_kg = 16.0;                              // M (Table 1)
  Vec3 size_m{0.525, 0.406, 0.395};                   // collision box L x W x H
  Vec3 inertia_kgm2{0.2568, 0.3841, 0.3716};          // diag(I), (38)
  Vec3 damping_quadratic_Nms2{0.29, 0.531, 0.345};    // a_i of Table 3
  Vec3 damping_linear_Nms{0.291, 0.373, 0.125};       // b_i of Table 3
  Vec3 drag_linear_Nspm{5.0, 10.0, 10.0};             // D_l (assumption, MODEL.md)
  Vec3 drag_quadratic_Ns2pm2{20.0, 40.0, 40.0};       // D_q (assumption, MODEL.md)
  double surge_gain_Nspm = 40.0;                      // k_u of the surge force
};

// MODEL.md: the controllers' defaults that follow the vehicle. I-hat is the true I; Theta_max is
// 4 x the vehicle's Theta = (Ixx, a_p, Iyy, a_q, Izz, a_r) (inertia and quadratic damping, (39)).
inline Vec3 inertia_estimate_of(const VehicleConfig& v) { return v.inertia_kgm2; }
inline Vec6 theta_max_of(const VehicleConfig& v) {
  const Vec3& I = v.inertia_kgm2;
  const Vec3& a = v.damping_quadratic_Nms2;
  return 4.0 * (Vec6() << I.x(), a.x(), I.y(), a.y(), I.z(), a.z()).finished();
}
// W = M g (PLANT.md 1): the default buoyancy of the plant and of the PID's estimate (neutral).
inline double weight_of(const VehicleConfig& v) { return v.mass_kg * kGravity_mps2; }

struct PidGains {
  Vec3 kp{60.0, 60.0, 45.0};
  Vec3 kd{35.0, 35.0, 25.0};
  Vec3 ki{10.0, 10.0, 5.0};
  ErrorFrame error_frame = ErrorFrame::kBody;
  // diag(I-hat) used by (36) and tau = I-hat T^u: the vehicle's inertia unless set.
  Vec3 inertia_estimate_kgm2 = inertia_estimate_of(VehicleConfig{});
  ValueSource inertia_estimate_from = ValueSource::kVehicle;
  // Restoring feed-forward (PLANT.md 1 seen from the controller): tau -= r_B-hat x f_B-hat with
  // f_B-hat = R^T [0, 0, -B-hat], from the controller's own estimates, not the plant's values.
  bool restoring_feedforward = false;
  Vec3 r_B_estimate_m{0.0, 0.0, -0.02};
  double buoyancy_estimate_N = 16.0 * kGravity_mps2;  // the weight M g unless set
  ValueSource buoyancy_estimate_from = ValueSource::kVehicle;
};

struct AdaptiveGains {
  Vec3 kd{20.0, 10.0, 10.0};             // K_D (Table 5)
  Vec3 lambda{25.0, 20.0, 20.0};         // Lambda (Table 5)
  Vec6 gamma = (Vec6() << 20, 20, 15, 15, 15, 15).finished();  // Gamma (Table 5)
  Vec6 theta0 = Vec6::Zero();            // Theta-hat(0) = (Ixx, a_p, Iyy, a_q, Izz, a_r)
  // Upper bound of the projection (14): 4 x the vehicle's Theta unless set.
  Vec6 theta_max = theta_max_of(VehicleConfig{});
  ValueSource theta_max_from = ValueSource::kVehicle;
  Regressor regressor = Regressor::kReference;
  // Restoring term (Fossen's regressor form): Theta gains the coefficient z_b B and Phi the
  // column -(e_3 x R^T e_3), so the law learns and cancels the pendulum moment of PLANT.md 1.
  bool restoring_term = false;
  double restoring_gamma = 20.0;      // its adaptation gain
  double restoring_theta0 = 0.0;      // its estimate at t = 0, N m
  double restoring_theta_max = 4.0 * 0.02 * 16.0 * kGravity_mps2;  // 4 x z_b W of PLANT.md, N m
};

struct ControllersConfig {
  double rate_hz = 1000.0;        // control rate; torque held between samples
  double torque_limit_Nm = 50.0;  // per-axis saturation (thruster limit)
  PidGains pid;
  AdaptiveGains adaptive;
};

struct ContactConfig {
  double stiffness_Npm = 5.0e5;         // normal spring per contact point
  double damping_Nspm = 3.0e3;          // normal damper per contact point
  double friction = 0.3;                // Coulomb coefficient
  double friction_speed_mps = 1.0e-3;   // regularisation speed of the friction law
  double margin_m = 0.02;               // gaps below this are tracked through the step
};

struct TankConfig {
  Vec3 size_m{30.0, 10.0, 10.0};        // inner dimensions along N, E, D
  Vec3 center_m{0.0, 0.0, 0.0};         // centre of the inner volume, NED
  double wall_thickness_m = 1.0;
  ContactConfig contact;
};

struct PhysicsConfig {
  double dt_s = 1.0e-3;            // fixed RK4 step; the control period is a multiple of it
  bool contacts = true;            // Bullet contact detection against the tank walls
  double max_rate_radps = 100.0;   // |w| above this ends the run as diverged
  double max_speed_mps = 100.0;    // |v| above this ends the run as diverged
};

struct InitialState {
  Vec3 position_m{0.0, 0.0, 0.0};   // p_N
  Vec3 euler_deg{0.0, 0.0, 0.0};    // (roll, pitch, yaw), ZYX
  Vec3 velocity_mps{0.0, 0.0, 0.0}; // v_B
  Vec3 rates_radps{0.0, 0.0, 0.0};  // w_B
};

struct ScheduleRow {
  double t_s = 0.0;        // start time of the row
  double u_mps = 0.0;      // desired surge speed
  double phi_deg = 0.0;    // desired roll
  double theta_deg = 0.0;  // desired pitch
  double psi_deg = 0.0;    // desired yaw
};

struct SmoothingConfig {
  bool enabled = false;      // minimum-jerk geodesic transition between rows
  double duration_s = 1.0;   // T_s, at most the shortest segment
};

std::vector<ScheduleRow> paper_table4_schedule();

// What a live run does when its scenario's duration is over (issue 16); a batch run just stops.
// hold: the last row's attitude at zero surge speed (the vehicle stops, away from the walls);
// pause: the simulation pauses; loop: the scenario starts again from its initial state.
enum class ScenarioEnd { kHold, kPause, kLoop };

struct ScenarioConfig {
  std::string name = "paper-table4";
  double duration_s = 50.0;
  ScenarioEnd end = ScenarioEnd::kHold;
  InitialState initial;
  std::vector<ScheduleRow> schedule = paper_table4_schedule();
  SmoothingConfig smoothing;
};

struct Config {
  ControllerKind controller = ControllerKind::kPid;
  VehicleConfig vehicle;
  ControllersConfig controllers;
  TankConfig tank;
  PhysicsConfig physics;
  PlantConfig plant;
  ScenarioConfig scenario;

  // Number of physics steps per control period.
  int control_ratio() const;
  double control_period_s() const { return physics.dt_s * control_ratio(); }
};

// Sets the controller values marked ValueSource::kVehicle from c.vehicle. io::config_from_json
// does it; a Config built in code that changes the vehicle calls it to keep them following.
void apply_vehicle_defaults(Config& c);

// Bad configuration, rejected at the boundary. `field` is the dotted path; what() is one line
// naming the field, the value and the valid range.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string field, const std::string& message)
      : std::runtime_error(message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

const char* to_string(ControllerKind k);
const char* to_string(ErrorFrame f);
const char* to_string(Regressor r);
const char* to_string(ScenarioEnd e);

}  // namespace auvtune::engine
