#include "plant.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace auvtune::engine {
namespace {
// The schedule's tolerance on times (MODEL.md "Setpoints"), used for the pulses' edges too.
constexpr double kTimeTolerance_s = 1e-9;
}  // namespace

// ---------------------------------------------------------------------------------------------
// Random processes and the disturbance torque (PLANT.md 3, 4)

GaussMarkov3::GaussMarkov3(const GaussMarkovConfig& c, double dt_s)
    : on_(c.sigma > 0.0), rng_(c.seed) {
  a_ = std::exp(-dt_s / c.tau_s);
  b_ = c.sigma * std::sqrt(1.0 - a_ * a_);
}

void GaussMarkov3::advance() {
  if (!on_) return;
  for (int i = 0; i < 3; ++i) x_[i] = a_ * x_[i] + b_ * rng_.next();
}

DisturbanceModel::DisturbanceModel(const DisturbanceConfig& c, double dt_s)
    : cfg_(c), random_(c.random, dt_s) {}

Vec3 DisturbanceModel::held_B_Nm(double t_k) const {
  Vec3 tau = cfg_.bias_Nm + random_.value();
  for (const TorquePulse& p : cfg_.pulses) {
    if (t_k >= p.t_start_s - kTimeTolerance_s && t_k < p.t_end_s - kTimeTolerance_s)
      tau += p.torque_Nm;
  }
  return tau;
}

Vec3 wave_torque_B_Nm(const std::vector<TorqueWave>& waves, double t_s) {
  Vec3 tau = Vec3::Zero();
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (const TorqueWave& w : waves)
    tau[w.axis] += w.amplitude_Nm * std::sin((2.0 * std::numbers::pi * w.frequency_hz) * t_s +
                                              w.phase_deg * kDeg);
  return tau;
}

WaveStages::WaveStages(const std::vector<TorqueWave>& waves, double h_s) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (const TorqueWave& w : waves) {
    Wave o;
    o.axis = w.axis;
    o.amplitude_Nm = w.amplitude_Nm;
    o.omega_radps = 2.0 * std::numbers::pi * w.frequency_hz;
    o.phase_rad = w.phase_deg * kDeg;
    o.sin_half = std::sin(0.5 * h_s * o.omega_radps);
    o.cos_half = std::cos(0.5 * h_s * o.omega_radps);
    o.sin_full = std::sin(h_s * o.omega_radps);
    o.cos_full = std::cos(h_s * o.omega_radps);
    waves_.push_back(o);
  }
}

void WaveStages::at(double t_k_s, Vec3 out[3]) const {
  out[0] = out[1] = out[2] = Vec3::Zero();
  for (const Wave& w : waves_) {
    // The argument as wave_torque_B_Nm forms it, so that out[0] is its value to the bit.
    const double s = std::sin(w.omega_radps * t_k_s + w.phase_rad);
    const double c = std::cos(w.omega_radps * t_k_s + w.phase_rad);
    out[0][w.axis] += w.amplitude_Nm * s;
    out[1][w.axis] += w.amplitude_Nm * (s * w.cos_half + c * w.sin_half);
    out[2][w.axis] += w.amplitude_Nm * (s * w.cos_full + c * w.sin_full);
  }
}

// ---------------------------------------------------------------------------------------------
// Sensors (PLANT.md 5)

SensorModel::SensorModel(const SensorsConfig& c, const RigidBodyState& x0, double dt_control_s)
    : cfg_(c), sqrt_dt_(std::sqrt(dt_control_s)), rng_(c.seed), seen_(x0) {
  // Before delay_samples measurements exist the controller sees the initial state.
  ring_.assign(static_cast<size_t>(c.delay_samples), x0);
}

const RigidBodyState& SensorModel::sample(const RigidBodyState& x) {
  RigidBodyState m = x;
  Vec3 n_gyro, delta;
  for (int i = 0; i < 3; ++i) n_gyro[i] = rng_.next();
  for (int i = 0; i < 3; ++i) delta[i] = rng_.next();
  // The gyro reads with this sample's bias b_k; the walk then moves it to b_k+1.
  m.w_B_radps = x.w_B_radps + bias_ + cfg_.gyro_sigma_radps * n_gyro;
  // q_m = q (x) exp(delta / 2), delta ~ N(0, sigma_a^2) per axis: an error in body axes.
  m.q_NB = (x.q_NB * quat_exp(cfg_.attitude_sigma_rad * delta)).normalized();
  for (int i = 0; i < 3; ++i) bias_[i] += cfg_.gyro_bias_walk_radps_sqrt_s * sqrt_dt_ * rng_.next();
  if (ring_.empty()) {
    seen_ = m;
  } else {
    // The oldest leaves, the newest takes its place.
    seen_ = ring_[next_];
    ring_[next_] = m;
    next_ = (next_ + 1) % ring_.size();
  }
  return seen_;
}

std::vector<RigidBodyState> SensorModel::delay_line() const {
  std::vector<RigidBodyState> out;
  out.reserve(ring_.size());
  for (size_t i = 0; i < ring_.size(); ++i) out.push_back(ring_[(next_ + i) % ring_.size()]);
  return out;
}

void SensorModel::set_delay_line(const std::vector<RigidBodyState>& oldest_first,
                                 const Vec3& bias_B_radps) {
  if (oldest_first.size() != ring_.size())
    throw std::invalid_argument("the delay line holds " + std::to_string(ring_.size()) +
                                " measurements, not " + std::to_string(oldest_first.size()));
  ring_ = oldest_first;
  next_ = 0;
  bias_ = bias_B_radps;
}

// ---------------------------------------------------------------------------------------------
// Thrusters (PLANT.md 6)

ConfigurationMatrix configuration_matrix(const std::vector<Thruster>& t) {
  ConfigurationMatrix B(6, static_cast<Eigen::Index>(t.size()));
  for (size_t i = 0; i < t.size(); ++i) {
    B.col(static_cast<Eigen::Index>(i)) << t[i].direction, t[i].position_m.cross(t[i].direction);
  }
  return B;
}

namespace {
// Singular values below this fraction of the largest are taken as zero: far above rounding
// (1e-16) and far below any physical lever arm ratio of a vehicle (1e-3).
constexpr double kRankTolerance = 1e-9;
}  // namespace

AllocationReport allocation_report(const std::vector<Thruster>& t) {
  AllocationReport r;
  r.thrusters = static_cast<int>(t.size());
  const Eigen::MatrixXd B = configuration_matrix(t);  // (the SVD wants a plain matrix)
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(B, Eigen::ComputeFullU);
  const Eigen::VectorXd& s = svd.singularValues();
  const double cut = kRankTolerance * (s.size() ? s[0] : 0.0);
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s[i] > cut) ++r.rank;
  // The left singular vectors past the rank span what B^T annihilates: no thrust produces them.
  for (int i = r.rank; i < 6; ++i) {
    Wrench6 u = svd.matrixU().col(i);
    // A sign convention, so that the report reads the same on every machine: largest entry > 0.
    Eigen::Index k;
    u.cwiseAbs().maxCoeff(&k);
    if (u[k] < 0) u = -u;
    // Rounded to 1e-12 (a report, read by people: 1, not 0.9999999999999996).
    for (Eigen::Index j = 0; j < 6; ++j) u[j] = std::round(u[j] * 1e12) / 1e12;
    r.unreachable.push_back(u);
  }
  return r;
}

ThrusterBank::ThrusterBank(const std::vector<Thruster>& thrusters, double dt_control_s) {
  const Eigen::Index n = static_cast<Eigen::Index>(thrusters.size());
  B_ = configuration_matrix(thrusters);
  // B^+ by the SVD, with the rank cut of allocation_report: least squares in the wrench, and the
  // least-norm thrust among those.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(B_, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double cut = kRankTolerance * (s.size() ? s[0] : 0.0);
  Eigen::VectorXd s_inv = Eigen::VectorXd::Zero(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s[i] > cut) s_inv[i] = 1.0 / s[i];
  B_pinv_ = svd.matrixV() * s_inv.asDiagonal() * svd.matrixU().transpose();
  f_min_.resize(n);
  f_max_.resize(n);
  lag_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Thruster& t = thrusters[static_cast<size_t>(i)];
    f_min_[i] = t.min_N;
    f_max_[i] = t.max_N;
    lag_[i] = t.time_constant_s > 0.0 ? std::exp(-dt_control_s / t.time_constant_s) : 0.0;
  }
  f_ = ThrustVector::Zero(n);
  f_cmd_ = ThrustVector::Zero(n);
}

void ThrusterBank::set_thrust_N(const ThrustVector& f) {
  if (f.size() != f_.size())
    throw std::invalid_argument("the bank has " + std::to_string(f_.size()) + " thrusters, not " +
                                std::to_string(f.size()));
  f_ = f;
}

Wrench6 ThrusterBank::update(const Wrench6& w_demanded) {
  // B^+ w_d and B F as plain loops: Eigen's products of these run-time-sized matrices went
  // through its general kernels, about twice the instructions for a 6 x 6 (issue 12).
  const Eigen::Index n = f_.size();
  at_limit_mask_ = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double f_alloc = 0.0;
    for (Eigen::Index j = 0; j < 6; ++j) f_alloc += B_pinv_(i, j) * w_demanded[j];
    f_cmd_[i] = std::clamp(f_alloc, f_min_[i], f_max_[i]);
    if (f_cmd_[i] != f_alloc) at_limit_mask_ |= 1u << i;
    // The exact first-order lag over one control period: F_k = f + (F_k-1 - f) exp(-T_c / T).
    f_[i] = f_cmd_[i] + (f_[i] - f_cmd_[i]) * lag_[i];
  }
  Wrench6 w = Wrench6::Zero();
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < 6; ++j) w[j] += B_(j, i) * f_[i];
  return w;
}

}  // namespace auvtune::engine
