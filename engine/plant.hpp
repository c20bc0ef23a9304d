// The plant's models beyond MODEL.md (PLANT.md): the random processes, the disturbance torque,
// the sensors and the thruster allocation. Each is a small class with its state; Simulation owns
// one of each that its config switches on. No I/O.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "dynamics.hpp"
#include "splitmix64.hpp"

namespace auvtune::engine {

// First-order Gauss-Markov per axis with the exact discretisation of PLANT.md 3:
// x_k+1 = a x_k + sigma sqrt(1 - a^2) N(0, 1), a = exp(-dt / tau), x_0 = 0. Draws x, y, z in order.
class GaussMarkov3 {
 public:
  GaussMarkov3() = default;
  GaussMarkov3(const GaussMarkovConfig& c, double dt_s);
  bool on() const { return on_; }
  const Vec3& value() const { return x_; }
  void advance();

 private:
  bool on_ = false;
  double a_ = 0.0, b_ = 0.0;
  Vec3 x_ = Vec3::Zero();
  GaussianStream rng_{1};
};

// The body-frame disturbance torque of PLANT.md 4. bias, pulses and random are held over a physics
// step at their value at its start; the wave is summed at each RK4 stage (wave_B_Nm).
class DisturbanceModel {
 public:
  DisturbanceModel() = default;
  DisturbanceModel(const DisturbanceConfig& c, double dt_s);
  // bias + pulses on at t_k + random's x_k: the part held over the step starting at t_k.
  Vec3 held_B_Nm(double t_k_s) const;
  // The random part's next value (once per physics step, after the step).
  void advance() { random_.advance(); }
  const std::vector<TorqueWave>& waves() const { return cfg_.wave; }

 private:
  DisturbanceConfig cfg_;
  GaussMarkov3 random_;
};

// Sum of the sinusoids at time t (PLANT.md 4).
Vec3 wave_torque_B_Nm(const std::vector<TorqueWave>& waves, double t_s);

// The same sum at one physics step's three distinct RK4 stage times t_k, t_k + h/2 and t_k + h,
// with one sincos per wave: the phase at t_k by sincos, the other two by the angle-addition
// formulas with the sine and cosine of the phase advances w h/2 and w h, computed once here.
// Three sines per wave and step were 7 % of the realistic run (issue 12); the two derived values
// differ from a direct sine by a few ulp of the amplitude.
class WaveStages {
 public:
  WaveStages() = default;
  WaveStages(const std::vector<TorqueWave>& waves, double h_s);
  bool empty() const { return waves_.empty(); }
  // out[0] at t_k (equal to wave_torque_B_Nm(waves, t_k)), out[1] at t_k + h/2, out[2] at t_k + h.
  void at(double t_k_s, Vec3 out[3]) const;

 private:
  struct Wave {
    int axis;
    double amplitude_Nm, omega_radps, phase_rad;
    double sin_half, cos_half, sin_full, cos_full;  // of w h/2 and w h
  };
  std::vector<Wave> waves_;
};

// What the controllers see (PLANT.md 5): gyro with white noise and a random-walk bias, an
// attitude with a small random rotation, both delay_samples control periods late. Draws per sample
// from one GaussianStream in the order gyro x, y, z, attitude x, y, z, then the bias walk x, y, z.
class SensorModel {
 public:
  SensorModel(const SensorsConfig& c, const RigidBodyState& x0, double dt_control_s);
  // Measures x at this control sample and returns the measurement the controller sees now: the
  // one made delay_samples samples ago, or x0 (unmeasured) before that many exist. Position and
  // velocity pass through unchanged.
  const RigidBodyState& sample(const RigidBodyState& x);
  const Vec3& gyro_bias_B_radps() const { return bias_; }
  // The measurements waiting in the delay line, oldest (the next one seen) first; empty without
  // a delay. With the bias, what a run carries between samples (linear analysis sets them).
  std::vector<RigidBodyState> delay_line() const;
  // Replaces them (delay_samples entries, std::invalid_argument otherwise) and the bias.
  void set_delay_line(const std::vector<RigidBodyState>& oldest_first, const Vec3& bias_B_radps);

 private:
  SensorsConfig cfg_;
  double sqrt_dt_;
  GaussianStream rng_;
  Vec3 bias_ = Vec3::Zero();
  // The delay line: delay_samples measurements, oldest at next_ (a ring, allocated once).
  std::vector<RigidBodyState> ring_;
  size_t next_ = 0;
  RigidBodyState seen_;
};

using Wrench6 = Eigen::Matrix<double, 6, 1>;  // [force (N), torque (N m)], body frame
// Sized at run time, at most kMaxThrusters: on the stack, so the control loop never allocates.
using ThrustVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxThrusters, 1>;
using ConfigurationMatrix = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxThrusters>;
using AllocationMatrix = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxThrusters, 6>;

// The configuration matrix's reach (PLANT.md 6): its rank, and an orthonormal basis of the wrench
// directions it cannot produce (empty at full rank 6).
struct AllocationReport {
  int thrusters = 0;
  int rank = 0;
  std::vector<Wrench6> unreachable;
};

// B = [d_1 ... d_n; r_1 x d_1 ... r_n x d_n], 6 x n.
ConfigurationMatrix configuration_matrix(const std::vector<Thruster>& t);
AllocationReport allocation_report(const std::vector<Thruster>& t);

// Pseudo-inverse allocation, clipping and the exact first-order lag of PLANT.md 6, sampled at the
// control period; F_-1 = 0.
class ThrusterBank {
 public:
  ThrusterBank(const std::vector<Thruster>& thrusters, double dt_control_s);
  int size() const { return static_cast<int>(f_.size()); }
  // Allocates the demanded wrench for this control sample and returns the achieved one, B F_k.
  Wrench6 update(const Wrench6& w_demanded);
  const ThrustVector& thrust_N() const { return f_; }        // F_k
  // Sets F_k-1, the lag's state (one value per thruster, std::invalid_argument otherwise).
  void set_thrust_N(const ThrustVector& f);
  const ThrustVector& command_N() const { return f_cmd_; }   // B^+ w_d clipped
  // Bit i: thruster i's B^+ w_d was outside [f_min, f_max] at the last sample.
  unsigned at_limit_mask() const { return at_limit_mask_; }
  bool at_limit(int i) const { return (at_limit_mask_ >> i) & 1u; }
  const AllocationMatrix& pseudo_inverse() const { return B_pinv_; }

 private:
  ConfigurationMatrix B_;
  AllocationMatrix B_pinv_;
  ThrustVector f_min_, f_max_, lag_;  // lag_i = exp(-T_c / T_i), 0 when T_i = 0
  ThrustVector f_, f_cmd_;
  unsigned at_limit_mask_ = 0;
};

// R^T e_3, the NED down axis in the body frame, for q = (qw, u) not necessarily unit (RK4 stages):
// the third row of R(q / |q|), [2(xz - wy), 2(yz + wx), w^2 - x^2 - y^2 + z^2] / |q|^2.
inline Vec3 down_axis_B(double qw, const Vec3& u) {
  const double k = 1.0 / (qw * qw + u.squaredNorm());
  return k * Vec3(2.0 * (u.x() * u.z() - qw * u.y()), 2.0 * (u.y() * u.z() + qw * u.x()),
                  qw * qw - u.x() * u.x() - u.y() * u.y() + u.z() * u.z());
}

// Hydrostatic force and moment of PLANT.md 1 for the body-to-NED rotation q (need not be unit):
// f = (W - B) R^T e_3, moment r_B x (-B R^T e_3). Inline: it runs in every RK4 stage.
inline BodyWrench hydrostatic_wrench_B(double weight_N, double buoyancy_N, const Vec3& r_B_m,
                                       const Quat& q_NB) {
  const Vec3 down_B = down_axis_B(q_NB.w(), q_NB.vec());
  BodyWrench out;
  out.f_B_N = (weight_N - buoyancy_N) * down_B;
  out.tau_B_Nm = r_B_m.cross(-buoyancy_N * down_B);
  return out;
}
// The Munk moment term v_r x (A_1 v_r) of PLANT.md 2 (it enters the rotational equation with a
// minus sign).
inline Vec3 munk_term_B(const Vec3& A1_kg, const Vec3& v_r_B_mps) {
  return v_r_B_mps.cross(A1_kg.cwiseProduct(v_r_B_mps));
}

}  // namespace auvtune::engine
