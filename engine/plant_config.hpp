// The plant beyond the paper (PLANT.md): hydrostatics, added mass, current, disturbance torque,
// sensors and thrusters. Every part is off by default, so that a default Config computes exactly
// MODEL.md's plant. The JSON keys of this block keep their unit suffixes (buoyancy_N, r_B_m, ...):
// they are the names the issue fixed for scripts and sweeps.
#pragma once

#include <cstdint>
#include <vector>

#include "so3.hpp"

namespace auvtune::engine {

inline constexpr double kGravity_mps2 = 9.81;  // g of PLANT.md 1
inline constexpr int kMaxThrusters = 16;       // a layout has 1 to 16 thrusters

// Where a value that defaults to something of the vehicle comes from: the vehicle (the default;
// io::config_from_json recomputes it from the config's vehicle) or the config itself.
enum class ValueSource { kVehicle, kExplicit };

// A first-order Gauss-Markov process per axis (PLANT.md 3, 4): stationary deviation sigma, time
// constant tau, its own seeded generator. sigma = 0 switches it off.
struct GaussMarkovConfig {
  double sigma = 0.0;     // stationary standard deviation (m/s for the current, N m for torque)
  double tau_s = 10.0;    // correlation time, s
  uint64_t seed = 1;      // SplitMix64 seed, a whole number
};

struct HydrostaticsConfig {
  bool enabled = false;
  double buoyancy_N = 16.0 * kGravity_mps2;  // B; the weight M g (neutral) unless set
  ValueSource buoyancy_from = ValueSource::kVehicle;
  Vec3 r_B_m{0.0, 0.0, -0.02};               // centre of buoyancy, body frame (2 cm above CG)
};

// Diagonal added mass (PLANT.md 2), an estimate for this hull (a box in water).
struct AddedMassConfig {
  bool enabled = false;
  Vec3 A1_kg{4.0, 12.0, 14.0};       // (A_u, A_v, A_w)
  Vec3 A2_kgm2{0.06, 0.09, 0.08};    // (A_p, A_q, A_r)
};

struct CurrentConfig {
  bool enabled = false;
  Vec3 velocity_ned_mps = Vec3::Zero();  // v_c0, NED
  GaussMarkovConfig gauss_markov;        // per-axis variation around v_c0 (sigma in m/s)
};

// A body-frame torque step on at t_start, off at t_end (a bump, a tether snag).
struct TorquePulse {
  double t_start_s = 0.0;
  double t_end_s = 0.0;
  Vec3 torque_Nm = Vec3::Zero();
};

// amplitude sin(2 pi f t + phase) about one body axis, evaluated at every RK4 stage.
struct TorqueWave {
  int axis = 0;                // 0 roll, 1 pitch, 2 yaw
  double amplitude_Nm = 0.0;
  double frequency_hz = 0.1;
  double phase_deg = 0.0;
};

struct DisturbanceConfig {
  Vec3 bias_Nm = Vec3::Zero();
  std::vector<TorquePulse> pulses;
  std::vector<TorqueWave> wave;
  GaussMarkovConfig random;  // sigma in N m
  bool any() const {
    return bias_Nm != Vec3::Zero() || !pulses.empty() || !wave.empty() || random.sigma > 0.0;
  }
};

struct SensorsConfig {
  bool enabled = false;
  double gyro_sigma_radps = 0.0;               // white noise per axis per control sample
  double gyro_bias_walk_radps_sqrt_s = 0.0;    // bias random walk density
  double attitude_sigma_rad = 0.0;             // AHRS error per axis per control sample
  int delay_samples = 0;                       // control periods between measuring and seeing
  uint64_t seed = 1;
};

enum class ActuatorModel { kTorqueBox, kThrusters };

struct Thruster {
  Vec3 position_m = Vec3::Zero();   // r_i, body frame
  Vec3 direction = Vec3::UnitX();   // d_i, unit, body frame
  double min_N = -40.0;             // f_min
  double max_N = 50.0;              // f_max
  double time_constant_s = 0.05;    // T_i of the first-order lag; 0 = instant
};

// PLANT.md 6: four horizontal thrusters at 45 degrees and two vertical ones (Table 1), an
// estimate from the render mesh. No roll authority.
std::vector<Thruster> default_thruster_layout();

struct ActuatorsConfig {
  ActuatorModel model = ActuatorModel::kTorqueBox;
  double torque_limit_Nm = 50.0;  // the box: tau_2 clipped per axis
  std::vector<Thruster> thrusters = default_thruster_layout();
};

struct PlantConfig {
  HydrostaticsConfig hydrostatics;
  AddedMassConfig added_mass;
  CurrentConfig current;
  DisturbanceConfig disturbance;
  SensorsConfig sensors;
  ActuatorsConfig actuators;

  bool thrusters() const { return actuators.model == ActuatorModel::kThrusters; }
  bool current_on() const { return current.enabled; }
  // Whether the rigid-body derivative needs the plant's terms (else MODEL.md's, unchanged).
  bool physics_on() const {
    return hydrostatics.enabled || added_mass.enabled || current.enabled || disturbance.any();
  }
};

const char* to_string(ActuatorModel m);

}  // namespace auvtune::engine
