// Tests of the plant beyond the paper (PLANT.md; engine/plant.hpp, dynamics.hpp, simulation.hpp):
// each part of PLANT.md 7 against a closed form or a limiting case written out here from
// PLANT.md's equations, not from the engine's code. Each test zeroes what its closed form leaves
// out (damping, drag, gains, contacts), so a wrong sign, a missing factor, a term at the wrong
// time or a draw in the wrong order shows up as a number. Seeds are fixed: every test is
// deterministic.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "plant.hpp"
#include "runner.hpp"
#include "simulation.hpp"

#include "lossless_vehicle.hpp"

namespace auvtune::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kG = 9.81;     // PLANT.md 1
constexpr double kDt_s = 1e-3;  // default physics step and control period

// Table 1 / (38), written out here rather than read from the engine.
constexpr double kMass_kg = 16.0;
const Vec3 kInertia{0.2568, 0.3841, 0.3716};
// PLANT.md 2's suggested added mass.
const Vec3 kA1{4.0, 12.0, 14.0};
const Vec3 kA2{0.06, 0.09, 0.08};

// ---------------------------------------------------------------------------------------------
// Helpers

// A config in which nothing acts unless a test switches it on: the PID with zero gains (zero
// torque whatever it sees), Table 3's damping and the translational drag zero, no surge force
// (k_u = 0 and one schedule row at rest), no contacts.
Config InertConfig(double duration_s) {
  Config c;
  c.controller = ControllerKind::kPid;
  c.controllers.pid.kp.setZero();
  c.controllers.pid.kd.setZero();
  c.controllers.pid.ki.setZero();
  c.vehicle.damping_quadratic_Nms2.setZero();
  c.vehicle.damping_linear_Nms.setZero();
  c.vehicle.drag_linear_Nspm.setZero();
  c.vehicle.drag_quadratic_Ns2pm2.setZero();
  c.vehicle.surge_gain_Nspm = 0.0;
  c.physics.contacts = false;
  c.scenario.schedule = {{0.0, 0.0, 0.0, 0.0, 0.0}};
  c.scenario.duration_s = duration_s;
  return c;
}

std::vector<ControlSample> Samples(const Config& c) {
  std::vector<ControlSample> out;
  const RunResult r = run_config(c, [&](const ControlSample& s) { out.push_back(s); });
  EXPECT_FALSE(r.fault.has_value()) << *r.fault;
  return out;
}


// The 13 numbers of a state, for bitwise comparison (memcmp: -0 vs +0 and NaN count as changes).
std::array<double, 13> Bits(const RigidBodyState& x) {
  return {x.p_N_m.x(),  x.p_N_m.y(),  x.p_N_m.z(),  x.v_B_mps.x(),  x.v_B_mps.y(),
          x.v_B_mps.z(), x.q_NB.w(),   x.q_NB.x(),   x.q_NB.y(),    x.q_NB.z(),
          x.w_B_radps.x(), x.w_B_radps.y(), x.w_B_radps.z()};
}
bool SameBits(const RigidBodyState& a, const RigidBodyState& b) {
  const auto x = Bits(a), y = Bits(b);
  return std::memcmp(x.data(), y.data(), sizeof(x)) == 0;
}
bool SameBits(const Vec3& a, const Vec3& b) {
  return std::memcmp(a.data(), b.data(), 3 * sizeof(double)) == 0;
}

// Everything a control sample reports that the plant can change, bitwise.
bool SameSample(const ControlSample& a, const ControlSample& b) {
  bool same = a.step == b.step && a.t_s == b.t_s && SameBits(a.x, b.x) &&
              SameBits(a.tau_B_Nm, b.tau_B_Nm) && SameBits(a.f_B_N, b.f_B_N) &&
              SameBits(a.euler_rad, b.euler_rad) && a.err_rad == b.err_rad &&
              a.saturated == b.saturated && a.contact == b.contact;
  const PlantTelemetry &p = a.plant, &q = b.plant;
  same = same && SameBits(p.measured, q.measured) &&
         SameBits(p.tau_demanded_B_Nm, q.tau_demanded_B_Nm) &&
         SameBits(p.tau_achieved_B_Nm, q.tau_achieved_B_Nm) &&
         SameBits(p.f_achieved_B_N, q.f_achieved_B_N) &&
         std::memcmp(p.thrust_N.data(), q.thrust_N.data(), sizeof(p.thrust_N)) == 0 &&
         p.at_limit_mask == q.at_limit_mask &&
         SameBits(p.tau_disturbance_B_Nm, q.tau_disturbance_B_Nm) &&
         SameBits(p.v_current_N_mps, q.v_current_N_mps);
  return same;
}

// Index of the first differing sample, or -1 when the series are bitwise equal.
long FirstDifference(const std::vector<ControlSample>& a, const std::vector<ControlSample>& b) {
  if (a.size() != b.size()) return 0;
  for (size_t k = 0; k < a.size(); ++k)
    if (!SameSample(a[k], b[k])) return static_cast<long>(k);
  return -1;
}

// R(q) = Rz(psi) Ry(theta) Rx(phi) by hand (Fossen's ZYX), as a quaternion.
Quat ZyxQuat(double roll, double pitch, double yaw) {
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
              Eigen::AngleAxisd(roll, Vec3::UnitX()));
}

// The rotation vector of a unit quaternion (the inverse of exp), hemisphere w >= 0.
Vec3 QuatLog(Quat q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-300) return Vec3::Zero();
  return 2.0 * std::atan2(s, q.w()) * q.vec() / s;
}

// Complete elliptic integral of the first kind K(k) = pi / (2 AGM(1, sqrt(1 - k^2))).
double EllipticK(double k) {
  double a = 1.0, b = std::sqrt(1.0 - k * k);
  for (int i = 0; i < 30; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return kPi / (2.0 * a);
}

// Times where `y` crosses zero (either direction), linear interpolation between samples.
std::vector<double> ZeroCrossings(const std::vector<double>& t, const std::vector<double>& y) {
  std::vector<double> out;
  for (size_t k = 1; k < y.size(); ++k) {
    if ((y[k - 1] < 0.0) != (y[k] < 0.0)) {
      const double s = y[k - 1] / (y[k - 1] - y[k]);
      out.push_back(t[k - 1] + s * (t[k] - t[k - 1]));
    }
  }
  return out;
}

// Period from zero crossings: consecutive crossings are half a period apart.
double PeriodFromCrossings(const std::vector<double>& c) {
  return 2.0 * (c.back() - c.front()) / static_cast<double>(c.size() - 1);
}

// ---------------------------------------------------------------------------------------------
// PLANT.md 1: hydrostatics

// f_W = R^T [0,0,W], f_B = R^T [0,0,-B], moment r_B x f_B. For r_B = (0,0,-z_b):
// roll phi alone: R^T e3 = (0, sin phi, cos phi), moment (-z_b B sin phi, 0, 0) (Fossen (4.6));
// pitch theta alone: R^T e3 = (-sin theta, 0, cos theta), moment (0, -z_b B sin theta, 0);
// the force is (W - B) R^T e3 in both.
TEST(PlantHydrostatics, RollAndPitchMomentsArePendulumTorques) {
  const double W = kMass_kg * kG, B = 0.97 * W, z_b = 0.02;
  const Vec3 r_B(0.0, 0.0, -z_b);
  for (double deg : {-60.0, -10.0, 2.0, 30.0, 89.0, 135.0}) {
    const double a = deg * kDegToRad;
    const BodyWrench roll = hydrostatic_wrench_B(W, B, r_B, ZyxQuat(a, 0.0, 0.0));
    EXPECT_NEAR(roll.tau_B_Nm.x(), -z_b * B * std::sin(a), 1e-12) << deg;
    EXPECT_NEAR(roll.tau_B_Nm.y(), 0.0, 1e-12) << deg;
    EXPECT_NEAR(roll.tau_B_Nm.z(), 0.0, 1e-12) << deg;
    EXPECT_NEAR((roll.f_B_N - (W - B) * Vec3(0.0, std::sin(a), std::cos(a))).norm(), 0.0, 1e-11)
        << deg;
    const BodyWrench pitch = hydrostatic_wrench_B(W, B, r_B, ZyxQuat(0.0, a, 0.0));
    EXPECT_NEAR(pitch.tau_B_Nm.x(), 0.0, 1e-12) << deg;
    EXPECT_NEAR(pitch.tau_B_Nm.y(), -z_b * B * std::sin(a), 1e-12) << deg;
    EXPECT_NEAR(pitch.tau_B_Nm.z(), 0.0, 1e-12) << deg;
    EXPECT_NEAR((pitch.f_B_N - (W - B) * Vec3(-std::sin(a), 0.0, std::cos(a))).norm(), 0.0, 1e-11)
        << deg;
  }
}

// A general attitude and a general r_B: moment r_B x (-B R^T e3), force (W - B) R^T e3, with R
// built here; yaw leaves R^T e3 unchanged; the quaternion need not be unit (dynamics.hpp: RK4
// stages drift off the sphere).
TEST(PlantHydrostatics, GeneralAttitudeMatchesTheDefinition) {
  const double W = kMass_kg * kG, B = 1.02 * W;
  const Vec3 r_B(0.01, -0.005, -0.03);
  const Quat q = ZyxQuat(0.3, -0.7, 2.1);
  const Vec3 down_B = q.toRotationMatrix().transpose() * Vec3::UnitZ();
  const BodyWrench h = hydrostatic_wrench_B(W, B, r_B, q);
  EXPECT_LT((h.tau_B_Nm - r_B.cross(-B * down_B)).norm(), 1e-12);
  EXPECT_LT((h.f_B_N - (W - B) * down_B).norm(), 1e-11);
  const BodyWrench h_yawed = hydrostatic_wrench_B(W, B, r_B, ZyxQuat(0.3, -0.7, -1.0));
  EXPECT_LT((h_yawed.tau_B_Nm - h.tau_B_Nm).norm(), 1e-12);
  const Quat q2(1.001 * q.w(), 1.001 * q.x(), 1.001 * q.y(), 1.001 * q.z());
  EXPECT_LT((hydrostatic_wrench_B(W, B, r_B, q2).tau_B_Nm - h.tau_B_Nm).norm(), 1e-12);
}

// Level and heavier than neutral, with added mass: the only force is (W - B) down, so
// (M + A_w) d2z/dt2 = W - B, z(t) = (W - B) t^2 / (2 (M + A_w)) (RK4 is exact on a quadratic).
TEST(PlantHydrostatics, NetWeightSinksWithAddedMassInHeave) {
  Config c = InertConfig(1.0);
  c.plant.hydrostatics.enabled = true;
  const double W = kMass_kg * kG, B = 0.98 * W;
  c.plant.hydrostatics.buoyancy_N = B;
  c.plant.hydrostatics.buoyancy_from = ValueSource::kExplicit;
  c.plant.added_mass.enabled = true;
  const auto s = Samples(c);
  ASSERT_EQ(s.size(), 1000u);
  for (const ControlSample& x : s) {
    const double z = 0.5 * (W - B) / (kMass_kg + kA1.z()) * x.t_s * x.t_s;
    ASSERT_NEAR(x.x.p_N_m.z(), z, 1e-12 + 1e-10 * z) << x.t_s;
    ASSERT_NEAR(x.x.p_N_m.x(), 0.0, 1e-15);
  }
  EXPECT_GT(s.back().x.p_N_m.z(), 0.05);  // it really sinks
}

// PLANT.md 7: the pendulum. Roll alone, damping off, zero torque: (I_xx + A_p) phi'' =
// -z_b B sin phi, exactly (w = (p, 0, 0) makes every cross term vanish, v stays 0 at neutral
// buoyancy). Small-angle period 2 pi sqrt((I_xx + A_p) / (z_b B)); the exact period at amplitude
// phi_0 is 4 sqrt(J / (z_b B)) K(sin(phi_0 / 2)) (about 1 + phi_0^2 / 16 = 1 + 8e-5 longer).
struct PendulumCase {
  int axis;          // 0 roll, 1 pitch
  bool added_mass;
};

double MeasuredPeriod(const PendulumCase& pc, double amplitude_deg, double duration_s) {
  Config c = InertConfig(duration_s);
  c.plant.hydrostatics.enabled = true;
  c.plant.hydrostatics.buoyancy_N = kMass_kg * kG;  // neutral, B = W
  c.plant.hydrostatics.r_B_m = Vec3(0.0, 0.0, -0.02);
  c.plant.added_mass.enabled = pc.added_mass;
  c.scenario.initial.euler_deg = Vec3::Zero();
  c.scenario.initial.euler_deg[pc.axis] = amplitude_deg;
  std::vector<double> t, angle;
  double off_axis = 0.0;
  for (const ControlSample& s : Samples(c)) {
    t.push_back(s.t_s);
    // Rotation about one body axis: q = (cos a/2, sin a/2 e_axis), a = 2 atan2(q_axis, q_w).
    angle.push_back(2.0 * std::atan2(s.x.q_NB.vec()[pc.axis], s.x.q_NB.w()));
    off_axis = std::max(off_axis, std::abs(s.x.q_NB.vec()[(pc.axis + 1) % 3]) +
                                      std::abs(s.x.q_NB.vec()[(pc.axis + 2) % 3]) +
                                      s.x.v_B_mps.norm());
  }
  EXPECT_LT(off_axis, 1e-12) << "the motion left the single axis";
  const std::vector<double> c0 = ZeroCrossings(t, angle);
  EXPECT_GE(c0.size(), 8u);
  return c0.size() < 2 ? 0.0 : PeriodFromCrossings(c0);
}

void CheckPendulum(const PendulumCase& pc) {
  const double amplitude_deg = 2.0;
  const double J = kInertia[pc.axis] + (pc.added_mass ? kA2[pc.axis] : 0.0);
  const double k = 0.02 * kMass_kg * kG;  // z_b B
  const double T_small = 2.0 * kPi * std::sqrt(J / k);
  const double T_exact =
      4.0 * std::sqrt(J / k) * EllipticK(std::sin(0.5 * amplitude_deg * kDegToRad));
  const double T = MeasuredPeriod(pc, amplitude_deg, 5.0 * T_small);
  EXPECT_NEAR(T / T_small, 1.0, 5e-3) << "measured " << T << " s, small-angle " << T_small;
  // RK4 at 1 ms and the interpolated crossings are far more accurate than 1e-5.
  EXPECT_NEAR(T / T_exact, 1.0, 1e-5) << "measured " << T << " s, exact " << T_exact;
}

TEST(PlantPendulum, RollPeriodWithAddedMass) { CheckPendulum({0, true}); }
TEST(PlantPendulum, RollPeriodWithoutAddedMass) { CheckPendulum({0, false}); }
TEST(PlantPendulum, PitchPeriodWithAddedMass) { CheckPendulum({1, true}); }

// The controllers' restoring switches with exact estimates: the PID's feed-forward
// -r_B-hat x f_B-hat and the adaptive law's column -(e_3 x R^T e_3) times z_b B are both minus
// the moment r_B x f_B = z_b B (e_3 x R^T e_3) of PLANT.md 1, so with every other gain zero a
// tilted vehicle at rest stays exactly where it is (without them it swings: the pendulum above).
TEST(PlantHydrostatics, RestoringCompensationHoldsATiltedVehicle) {
  const double z_b = 0.03, B = kMass_kg * kG;
  for (ControllerKind kind : {ControllerKind::kPid, ControllerKind::kAdaptive}) {
    Config c = InertConfig(3.0);
    c.controller = kind;
    c.plant.hydrostatics.enabled = true;
    c.plant.hydrostatics.r_B_m = Vec3(0.0, 0.0, -z_b);
    c.plant.hydrostatics.buoyancy_N = B;
    c.scenario.initial.euler_deg = Vec3(20.0, -30.0, 40.0);
    c.controllers.pid.restoring_feedforward = true;
    c.controllers.pid.r_B_estimate_m = Vec3(0.0, 0.0, -z_b);
    c.controllers.pid.buoyancy_estimate_N = B;
    AdaptiveGains& a = c.controllers.adaptive;
    a.kd.setZero();
    a.lambda.setZero();
    a.gamma.setZero();
    a.theta0.setZero();
    a.restoring_term = true;
    a.restoring_gamma = 0.0;
    a.restoring_theta0 = z_b * B;
    a.restoring_theta_max = 10.0 * z_b * B;
    const auto s = Samples(c);
    const Quat q0 = s.front().x.q_NB;
    double worst_angle = 0.0, worst_rate = 0.0;
    for (const ControlSample& x : s) {
      worst_angle = std::max(worst_angle, QuatLog(q0.conjugate() * x.x.q_NB).norm());
      worst_rate = std::max(worst_rate, x.x.w_B_radps.norm());
    }
    EXPECT_LT(worst_angle, 1e-9) << to_string(kind);
    EXPECT_LT(worst_rate, 1e-9) << to_string(kind);
    // And the torque really was there to cancel: |r_B x f_B| = z_b B |sin(tilt)|.
    EXPECT_GT(s.front().tau_B_Nm.norm(), 0.5) << to_string(kind);
  }
}

// ---------------------------------------------------------------------------------------------
// PLANT.md 3: current

// Without added mass the current enters only the drag on v_r, a force through the centre of
// mass: the attitude (q, w) of the paper's scenario is the same with and without it, while the
// position is not.
TEST(PlantCurrent, WithoutAddedMassAttitudeIsUnchanged) {
  Config still;
  still.physics.contacts = false;
  still.scenario.duration_s = 10.0;  // rows 0 and 1 of Table 4: a 20/20 deg step at 5 s
  Config flow = still;
  flow.plant.current.enabled = true;
  flow.plant.current.velocity_ned_mps = Vec3(0.3, -0.25, 0.1);
  flow.plant.current.gauss_markov = {0.05, 2.0, 99};  // and a varying one
  const auto a = Samples(still), b = Samples(flow);
  ASSERT_EQ(a.size(), b.size());
  double dq = 0.0, dw = 0.0, de = 0.0, dp = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    dq = std::max(dq, (a[k].x.q_NB.coeffs() - b[k].x.q_NB.coeffs()).cwiseAbs().maxCoeff());
    dw = std::max(dw, (a[k].x.w_B_radps - b[k].x.w_B_radps).cwiseAbs().maxCoeff());
    de = std::max(de, (a[k].euler_rad - b[k].euler_rad).cwiseAbs().maxCoeff());
    dp = std::max(dp, (a[k].x.p_N_m - b[k].x.p_N_m).norm());
  }
  EXPECT_LE(dq, 1e-12);
  EXPECT_LE(dw, 1e-12);
  EXPECT_LE(de, 1e-12);
  EXPECT_GT(dp, 0.5) << "the current must move the vehicle";
  // The comparison can fail: with added mass the Munk moment of v_r turns the vehicle.
  Config still_am = still, flow_am = flow;
  still_am.plant.added_mass.enabled = flow_am.plant.added_mass.enabled = true;
  const auto c = Samples(still_am), d = Samples(flow_am);
  double dq_am = 0.0;
  for (size_t k = 0; k < c.size(); ++k)
    dq_am = std::max(dq_am, (c[k].x.q_NB.coeffs() - d[k].x.q_NB.coeffs()).cwiseAbs().maxCoeff());
  EXPECT_GT(dq_am, 1e-6);
}

// A vehicle at rest in the water (v = R^T v_c) with added mass, spinning about its principal z
// axis, no forces: v_r = 0 and the NED velocity stays v_c. Check of the current's added-mass
// terms: with v = R^T v_c, dv/dt = -w x v, and (M + A_1)(-w x v) = -M w x v - w x (A_1 v_r)
// - A_1 (w x R^T v_c) + 0 holds only with the last term's sign as in PLANT.md 2. So
// p(t) = v_c t, v_B(t) = R(t)^T v_c, and r stays constant (no Munk moment at v_r = 0).
TEST(PlantCurrent, VehicleDriftingWithTheWaterFeelsNothing) {
  Config c = InertConfig(5.0);
  c.plant.added_mass.enabled = true;
  c.plant.current.enabled = true;
  const Vec3 v_c(0.3, 0.2, -0.1);
  c.plant.current.velocity_ned_mps = v_c;
  c.scenario.initial.velocity_mps = v_c;  // R(0) = I
  c.scenario.initial.rates_radps = Vec3(0.0, 0.0, 0.5);
  // Drag on, so that a wrong v_r shows too.
  c.vehicle.drag_linear_Nspm = Vec3(5.0, 10.0, 10.0);
  c.vehicle.drag_quadratic_Ns2pm2 = Vec3(20.0, 40.0, 40.0);
  double worst_p = 0.0, worst_v = 0.0, worst_w = 0.0;
  for (const ControlSample& s : Samples(c)) {
    worst_p = std::max(worst_p, (s.x.p_N_m - v_c * s.t_s).norm());
    worst_v = std::max(worst_v,
                       (s.x.v_B_mps - s.x.q_NB.toRotationMatrix().transpose() * v_c).norm());
    worst_w = std::max(worst_w, (s.x.w_B_radps - Vec3(0.0, 0.0, 0.5)).norm());
  }
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_v, 1e-9);
  EXPECT_LT(worst_w, 1e-12);
}

// The plant's normals (the ziggurat of splitmix64.hpp): 1e6 draws of a fixed seed against N(0, 1).
// Standard errors: mean 0.001, variance 0.0014, fourth moment 0.0098; the share beyond the
// ziggurat's tail start R = 3.4426 (2 (1 - Phi(R)) = 5.76e-4, through the tail branch) 2.4e-5,
// and each share below a quantile at most 5e-4. The bounds are 4 to 5 of them, so a wrong strip
// table, wedge test or tail shows and the fixed seed keeps the test deterministic.
TEST(PlantNoise, ZigguratNormalsHaveTheNormalMomentsTailAndQuantiles) {
  GaussianStream rng(2024);
  const int n = 1000000;
  double s1 = 0, s2 = 0, s4 = 0;
  long beyond_R = 0;
  const double q[] = {-1.959964, -1.0, 0.0, 0.674490, 2.575829};  // Phi = .025 .1587 .5 .75 .995
  const double p[] = {0.025, 0.158655, 0.5, 0.75, 0.995};
  long below[5] = {0, 0, 0, 0, 0};
  for (int k = 0; k < n; ++k) {
    const double z = rng.next();
    s1 += z;
    s2 += z * z;
    s4 += z * z * z * z;
    beyond_R += std::abs(z) > ZigguratTable::kR;
    for (int j = 0; j < 5; ++j) below[j] += z < q[j];
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.005);
  EXPECT_NEAR(s2 / n, 1.0, 0.007);
  EXPECT_NEAR(s4 / n, 3.0, 0.05);
  EXPECT_NEAR(static_cast<double>(beyond_R) / n, 5.76e-4, 1.2e-4);
  for (int j = 0; j < 5; ++j)
    EXPECT_NEAR(static_cast<double>(below[j]) / n, p[j], 5 * std::sqrt(p[j] * (1 - p[j]) / n)) << j;
}

// PLANT.md 3: x_k+1 = a x_k + sigma sqrt(1 - a^2) N(0,1), a = exp(-dt / T), x_0 = 0: stationary
// standard deviation sigma and lag-1 autocorrelation a. With T = dt (a = 1/e), 1e5 steps give
// the sample sigma a standard error of about sqrt((1 + a^2) / (1 - a^2) / (2 N)) = 0.26 %, the
// lag-1 correlation one of sqrt((1 - a^2) / N) = 0.003: 1 % and 0.012 are about 4 of them.
TEST(PlantCurrent, GaussMarkovHasItsStationarySigmaAndCorrelation) {
  const double sigma = 0.2, dt = 1e-3;
  GaussMarkov3 gm({sigma, dt, 4242}, dt);
  ASSERT_TRUE(gm.on());
  EXPECT_EQ(gm.value(), Vec3::Zero());  // x_0 = 0
  const int n = 100000;
  const double a = std::exp(-1.0);
  Vec3 s1 = Vec3::Zero(), s2 = Vec3::Zero(), s11 = Vec3::Zero();
  Vec3 prev = Vec3::Zero();
  for (int k = 0; k < 100; ++k) gm.advance();  // forget x_0 (a^100 = e^-100)
  prev = gm.value();
  for (int k = 0; k < n; ++k) {
    gm.advance();
    const Vec3 x = gm.value();
    s1 += x;
    s2 += x.cwiseProduct(x);
    s11 += x.cwiseProduct(prev);
    prev = x;
  }
  for (int i = 0; i < 3; ++i) {
    const double mean = s1[i] / n;
    const double sd = std::sqrt(s2[i] / n - mean * mean);
    EXPECT_NEAR(sd / sigma, 1.0, 0.01) << i;
    EXPECT_NEAR(mean / sigma, 0.0, 0.03) << i;  // standard error 0.0067 sigma here
    EXPECT_NEAR((s11[i] / n) / (s2[i] / n), a, 0.012) << i;
  }
  // sigma = 0 is off: the value stays 0.
  GaussMarkov3 off({0.0, 1.0, 1}, dt);
  EXPECT_FALSE(off.on());
  off.advance();
  EXPECT_EQ(off.value(), Vec3::Zero());
}

// ---------------------------------------------------------------------------------------------
// PLANT.md 2: added mass, the Munk moment

// v_r x (A_1 v_r) at v_r = (u, v, w): ((A_w - A_v) v w, (A_u - A_w) w u, (A_v - A_u) u v); at
// w = 0 it is (0, 0, (A_v - A_u) u v).
TEST(PlantAddedMass, MunkTermSizeAndSign) {
  for (const Vec3& vr : {Vec3(1.0, 0.5, 0.0), Vec3(-0.7, 0.3, 0.0), Vec3(0.4, -1.1, 0.0)}) {
    const Vec3 m = munk_term_B(kA1, vr);
    EXPECT_NEAR(m.x(), 0.0, 1e-15);
    EXPECT_NEAR(m.y(), 0.0, 1e-15);
    EXPECT_NEAR(m.z(), (kA1.y() - kA1.x()) * vr.x() * vr.y(), 1e-14);
  }
  const Vec3 vr(0.4, -0.6, 0.9);
  const Vec3 expected((kA1.z() - kA1.y()) * vr.y() * vr.z(), (kA1.x() - kA1.z()) * vr.z() * vr.x(),
                      (kA1.y() - kA1.x()) * vr.x() * vr.y());
  EXPECT_LT((munk_term_B(kA1, vr) - expected).norm(), 1e-14);
}

// One RK4 step from w = 0 at v = (u, v, 0), added mass on, nothing else: (I_zz + A_r) dr/dt =
// -(A_v - A_u) u v. The estimate (w_1 - w_0) / h has error O(h^2) here (dv/dt = 0 at w = 0), so
// 1e-6 relative at h = 1e-4. With A_v > A_u, u > 0, v > 0 the nose turns to port, away from the
// velocity: broadside.
TEST(PlantAddedMass, MunkMomentTurnsTheHullThroughRk4) {
  const VehicleConfig veh = LosslessVehicle();
  PlantConfig pc;
  pc.added_mass.enabled = true;
  const PlantStep ps = make_plant_step(veh, &pc);
  const double h = 1e-4;
  for (const Vec3& v : {Vec3(1.0, 0.5, 0.0), Vec3(-0.8, 0.5, 0.0)}) {
    RigidBodyState x;
    x.v_B_mps = v;
    const RigidBodyState x1 = rk4_step(veh, x, BodyWrench{}, nullptr, ContactConfig{}, h, ps);
    const Vec3 alpha = x1.w_B_radps / h;
    const double expected = -(kA1.y() - kA1.x()) * v.x() * v.y() / (kInertia.z() + kA2.z());
    EXPECT_NEAR(alpha.z() / expected, 1.0, 1e-6) << v.transpose();
    EXPECT_NEAR(alpha.x(), 0.0, 1e-9);
    EXPECT_NEAR(alpha.y(), 0.0, 1e-9);
    EXPECT_LT(alpha.z() * v.x() * v.y(), 0.0);  // opposite to u v: broadside
  }
  // Without added mass there is no Munk moment.
  pc.added_mass.enabled = false;
  RigidBodyState x;
  x.v_B_mps = Vec3(1.0, 0.5, 0.0);
  EXPECT_EQ(rk4_step(veh, x, BodyWrench{}, nullptr, ContactConfig{}, h, ps).w_B_radps,
            Vec3::Zero());
}

// From rest, a constant wrench: (M + A_1) dv/dt = F, (I + A_2) dw/dt = T at t = 0; one small step
// estimates both (the cross terms are O(h^2)).
TEST(PlantAddedMass, AddedMassJoinsTheInertia) {
  const VehicleConfig veh = LosslessVehicle();
  PlantConfig pc;
  pc.added_mass.enabled = true;
  const PlantStep ps = make_plant_step(veh, &pc);
  const double h = 1e-4;
  BodyWrench u;
  u.f_B_N = Vec3(10.0, -20.0, 30.0);
  u.tau_B_Nm = Vec3(1.0, 2.0, -3.0);
  const RigidBodyState x1 = rk4_step(veh, RigidBodyState{}, u, nullptr, ContactConfig{}, h, ps);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(x1.v_B_mps[i] / h / (u.f_B_N[i] / (kMass_kg + kA1[i])), 1.0, 1e-6) << i;
    EXPECT_NEAR(x1.w_B_radps[i] / h / (u.tau_B_Nm[i] / (kInertia[i] + kA2[i])), 1.0, 1e-6) << i;
  }
}

// ---------------------------------------------------------------------------------------------
// PLANT.md 4: disturbance torque

// A 5 N m pitch pulse from 1.0 s to 1.2 s, everything else off: w = (0, q, 0) keeps w x I w = 0,
// so I_yy dq/dt = tau and I_yy (q(2 s) - q(0)) = 5 x 0.2 = 1 N m s. Held per physics step at its
// value at t_k, on for t_k = k ms with 1.0 <= t_k < 1.2, i.e. k = 1000 ... 1199: the sample at
// step k (the state before that step) has q = 5 h clamp(k - 1000, 0, 200) / I_yy.
void CheckPitchPulse(bool added_mass) {
  Config c = InertConfig(2.0);
  c.plant.disturbance.pulses = {{1.0, 1.2, Vec3(0.0, 5.0, 0.0)}};
  c.plant.added_mass.enabled = added_mass;
  const double J = kInertia.y() + (added_mass ? kA2.y() : 0.0);
  const auto s = Samples(c);
  ASSERT_EQ(s.size(), 2000u);
  for (const ControlSample& x : s) {
    const long on_steps = std::clamp(x.step - 1000L, 0L, 200L);
    ASSERT_NEAR(x.x.w_B_radps.y(), 5.0 * kDt_s * static_cast<double>(on_steps) / J, 1e-12)
        << "step " << x.step;
    ASSERT_NEAR(x.x.w_B_radps.x(), 0.0, 1e-15);
    ASSERT_NEAR(x.x.w_B_radps.z(), 0.0, 1e-15);
    const bool on = x.step >= 1000 && x.step < 1200;
    ASSERT_EQ(x.plant.tau_disturbance_B_Nm, Vec3(0.0, on ? 5.0 : 0.0, 0.0)) << "step " << x.step;
  }
  // The impulse: J dq = 5 N m x 0.2 s.
  EXPECT_NEAR(J * s.back().x.w_B_radps.y() / (5.0 * 0.2), 1.0, 1e-9);
}
TEST(PlantDisturbance, PulseImpulseEqualsAngularMomentumChange) { CheckPitchPulse(false); }
TEST(PlantDisturbance, PulseImpulseWithAddedMass) { CheckPitchPulse(true); }

// A pulse whose edges fall between physics steps is held at each step's start value: from
// 0.5003 s to 0.7 s it is on at t_k = 0.501 ... 0.699 s, 199 steps, impulse 199 h tau (not 0.1997
// tau).
TEST(PlantDisturbance, PulseHeldAtStepStart) {
  Config c = InertConfig(1.0);
  c.plant.disturbance.pulses = {{0.5003, 0.7, Vec3(0.0, 0.0, -3.0)}};
  const auto s = Samples(c);
  EXPECT_NEAR(kInertia.z() * s.back().x.w_B_radps.z(), -3.0 * 199.0 * kDt_s, 1e-13);
}

// The edges' 1e-9 s tolerance, read as the schedule's (MODEL.md "Setpoints": an edge at T is
// reached by t >= T - 1e-9): on when t >= t_start - 1e-9 and not t >= t_end - 1e-9.
TEST(PlantDisturbance, PulseEdgesHaveTheScheduleTolerance) {
  DisturbanceConfig dc;
  dc.pulses = {{1.0, 1.2, Vec3(0.0, 5.0, 0.0)}};
  dc.bias_Nm = Vec3(0.5, 0.0, 0.0);
  const DisturbanceModel m(dc, kDt_s);
  auto on = [&](double t) { return m.held_B_Nm(t).y() == 5.0; };
  EXPECT_FALSE(on(1.0 - 2e-9));
  EXPECT_TRUE(on(1.0 - 0.5e-9));
  EXPECT_TRUE(on(1.0));
  EXPECT_TRUE(on(1.1));
  EXPECT_TRUE(on(1.2 - 2e-9));
  EXPECT_FALSE(on(1.2 - 0.5e-9));
  EXPECT_FALSE(on(1.2));
  EXPECT_EQ(m.held_B_Nm(0.0), Vec3(0.5, 0.0, 0.0));  // the bias is always there
}

// A bias is a constant torque: I_yy q(t) = b t. A wave A sin(2 pi f t + phase) about x, evaluated
// at each RK4 stage's time: I_xx p(t) = A / (2 pi f) (cos(phase) - cos(2 pi f t + phase)), to
// RK4's O(h^4); a wave held at t_k would be off by about A h / (2 I_xx) = 4e-3 rad/s.
TEST(PlantDisturbance, BiasAndWaveIntegrateToTheirClosedForms) {
  // One axis per run, so that w x I w = 0 and the closed forms are exact.
  const double A = 2.0, f = 0.7, ph = 30.0 * kDegToRad, b = 0.3;
  double worst_p = 0.0, worst_q = 0.0;
  Config cw = InertConfig(2.0);
  cw.plant.disturbance.wave = {{0, A, f, 30.0}};
  Config cb = InertConfig(2.0);
  cb.plant.disturbance.bias_Nm = Vec3(0.0, b, 0.0);
  for (const ControlSample& s : Samples(cw)) {
    const double wf = 2.0 * kPi * f;
    const double p = A / (wf * kInertia.x()) * (std::cos(ph) - std::cos(wf * s.t_s + ph));
    worst_p = std::max(worst_p, std::abs(s.x.w_B_radps.x() - p));
    // The telemetry reports the wave at the sample time.
    ASSERT_NEAR(s.plant.tau_disturbance_B_Nm.x(), A * std::sin(wf * s.t_s + ph), 1e-12);
  }
  for (const ControlSample& s : Samples(cb))
    worst_q = std::max(worst_q, std::abs(s.x.w_B_radps.y() - b * s.t_s / kInertia.y()));
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_LT(worst_q, 1e-12);
}

// The step's three stage values from one sincos per wave: the first is wave_torque_B_Nm's to the
// bit (the telemetry's), the other two agree with a direct sine at the stage time to a few ulp
// of the amplitudes, over a long run (t to 600 s, so the argument is large) and several waves,
// two on one axis.
TEST(PlantDisturbance, WaveStagesAreTheWaveAtTheStageTimes) {
  const std::vector<TorqueWave> waves = {
      {0, 2.0, 0.7, 30.0}, {1, 0.5, 0.2, -90.0}, {1, 0.25, 3.1, 12.5}, {2, 1.0, 0.05, 0.0}};
  const double h = 1e-3;
  const WaveStages stages(waves, h);
  double worst = 0.0;
  for (long k = 0; k < 600000; k += 997) {
    const double t = k * h;
    Vec3 out[3];
    stages.at(t, out);
    const Vec3 direct0 = wave_torque_B_Nm(waves, t);
    for (int a = 0; a < 3; ++a) ASSERT_EQ(out[0][a], direct0[a]) << "t = " << t;
    for (int i = 1; i < 3; ++i) {
      const Vec3 direct = wave_torque_B_Nm(waves, t + 0.5 * h * i);
      worst = std::max(worst, (out[i] - direct).cwiseAbs().maxCoeff());
    }
  }
  // The argument w t reaches 1.2e4 rad, where one ulp is 2e-12: the stage time's own rounding
  // in the direct sine is that large, so the bound is set by the argument, not the formula.
  EXPECT_LT(worst, 2e-11);
  EXPECT_TRUE(WaveStages({}, h).empty());
}

// ---------------------------------------------------------------------------------------------
// PLANT.md 5: sensors

RigidBodyState GenericState() {
  RigidBodyState x;
  x.p_N_m = Vec3(1.0, -2.0, 0.5);
  x.v_B_mps = Vec3(0.4, 0.05, -0.02);
  x.q_NB = ZyxQuat(0.3, -0.5, 1.9);
  x.w_B_radps = Vec3(0.1, -0.2, 0.3);
  return x;
}

// 1e5 samples of one fixed state. Gyro error e = w_m - w ~ N(0, sigma_g^2) and the attitude
// error delta = log(q^* (x) q_m) ~ N(0, sigma_a^2) per axis (PLANT.md 5). Criteria: the sample
// mean has standard error sigma / sqrt(N) = 0.0032 sigma, so |mean| < 0.01 sigma is a 3.2-SE
// bound; the sample sigma has standard error sigma / sqrt(2N) = 0.0022 sigma, so 1 % is 4.5 SE.
// The seed is fixed, so the test is deterministic; a wrong sigma (a factor 2 on delta, sqrt(dt)
// where none belongs) or a bias misses by far more. Different axes and the two sensors are
// independent: correlation |rho| < 5 / sqrt(N); successive samples too (white noise).
TEST(PlantSensors, NoiseHasItsMeanAndSigma) {
  SensorsConfig sc;
  sc.enabled = true;
  sc.gyro_sigma_radps = 0.01;
  sc.attitude_sigma_rad = 0.02;
  sc.seed = 20240611;
  const RigidBodyState x = GenericState();
  SensorModel sensor(sc, x, kDt_s);
  const int n = 100000;
  using Vec6d = Eigen::Matrix<double, 6, 1>;
  Vec6d s1 = Vec6d::Zero(), s2 = Vec6d::Zero(), lag1 = Vec6d::Zero(), prev = Vec6d::Zero();
  Eigen::Matrix<double, 6, 6> cross = Eigen::Matrix<double, 6, 6>::Zero();
  for (int k = 0; k < n; ++k) {
    const RigidBodyState m = sensor.sample(x);
    ASSERT_TRUE(SameBits(m.p_N_m, x.p_N_m));      // position and velocity pass through
    ASSERT_TRUE(SameBits(m.v_B_mps, x.v_B_mps));
    ASSERT_NEAR(m.q_NB.norm(), 1.0, 1e-15);
    Vec6d e;
    e << m.w_B_radps - x.w_B_radps, QuatLog(x.q_NB.conjugate() * m.q_NB);
    s1 += e;
    s2 += e.cwiseProduct(e);
    cross += e * e.transpose();
    if (k > 0) lag1 += e.cwiseProduct(prev);
    prev = e;
  }
  const Vec6d sigma = (Vec6d() << 0.01, 0.01, 0.01, 0.02, 0.02, 0.02).finished();
  const Vec6d mean = s1 / n;
  for (int i = 0; i < 6; ++i) {
    const double sd = std::sqrt(s2[i] / n - mean[i] * mean[i]);
    EXPECT_LT(std::abs(mean[i]) / sigma[i], 0.01) << "axis " << i;
    EXPECT_NEAR(sd / sigma[i], 1.0, 0.01) << "axis " << i;
    EXPECT_LT(std::abs(lag1[i] / (n - 1)) / (sigma[i] * sigma[i]), 5.0 / std::sqrt(n)) << i;
    for (int j = 0; j < i; ++j)
      EXPECT_LT(std::abs(cross(i, j) / n) / (sigma[i] * sigma[j]), 5.0 / std::sqrt(n)) << i << j;
  }
}

// The draw order of PLANT.md 5 (one SplitMix64, gyro x, y, z, then attitude x, y, z), and the
// attitude error in body axes (q_m = q (x) exp(delta / 2), right-multiplied): the first sample is
// w + sigma_g (n0, n1, n2) and q (x) exp(sigma_a (n3, n4, n5)). A left-multiplied error would
// have the same statistics as the test above; this one tells them apart.
TEST(PlantSensors, FirstSampleUsesTheDrawOrderAndBodyAxes) {
  SensorsConfig sc;
  sc.enabled = true;
  sc.gyro_sigma_radps = 0.01;
  sc.attitude_sigma_rad = 0.05;
  sc.seed = 77;
  const RigidBodyState x = GenericState();
  SensorModel sensor(sc, x, kDt_s);
  GaussianStream rng(77);
  Vec3 n_g, n_a;
  for (int i = 0; i < 3; ++i) n_g[i] = rng.next();
  for (int i = 0; i < 3; ++i) n_a[i] = rng.next();
  const RigidBodyState m = sensor.sample(x);
  EXPECT_LT((m.w_B_radps - (x.w_B_radps + 0.01 * n_g)).norm(), 1e-15);
  const Vec3 delta = QuatLog(x.q_NB.conjugate() * m.q_NB);
  EXPECT_LT((delta - 0.05 * n_a).norm(), 1e-13) << delta.transpose() << " vs "
                                                << (0.05 * n_a).transpose();
}

// The bias: b(0) = 0, b_k+1 = b_k + sigma_b sqrt(dt) N(0,1): with no white noise the first
// reading is exact and the increments of the gyro error have sigma sigma_b sqrt(dt) (1 %, as
// above) and zero mean.
TEST(PlantSensors, GyroBiasIsARandomWalk) {
  SensorsConfig sc;
  sc.enabled = true;
  sc.gyro_bias_walk_radps_sqrt_s = 0.005;
  sc.seed = 5;
  const double dt = 2e-3;
  const RigidBodyState x = GenericState();
  SensorModel sensor(sc, x, dt);
  const int n = 100000;
  const double sd_step = 0.005 * std::sqrt(dt);
  Vec3 prev = sensor.sample(x).w_B_radps - x.w_B_radps;
  EXPECT_EQ(prev, Vec3::Zero());
  Vec3 s1 = Vec3::Zero(), s2 = Vec3::Zero();
  for (int k = 1; k < n; ++k) {
    const Vec3 e = sensor.sample(x).w_B_radps - x.w_B_radps;
    const Vec3 d = e - prev;
    s1 += d;
    s2 += d.cwiseProduct(d);
    prev = e;
  }
  for (int i = 0; i < 3; ++i) {
    const double mean = s1[i] / (n - 1);
    EXPECT_LT(std::abs(mean) / sd_step, 0.01) << i;
    EXPECT_NEAR(std::sqrt(s2[i] / (n - 1) - mean * mean) / sd_step, 1.0, 0.01) << i;
  }
  EXPECT_GT(sensor.gyro_bias_B_radps().norm(), 0.0);
}

// The delay: zero gains and an initial rate, so the true motion does not depend on what the
// controller sees. With delay N the measured series is the delay-0 series shifted by exactly N
// samples (bitwise: same seed, same draws at the same true states), and the first N samples
// show the initial state.
TEST(PlantSensors, DelayShiftsTheMeasuredSeriesByExactlyNSamples) {
  Config c0 = InertConfig(1.0);
  c0.scenario.initial.euler_deg = Vec3(10.0, 5.0, -20.0);
  c0.scenario.initial.rates_radps = Vec3(0.3, -0.2, 0.5);
  c0.scenario.initial.velocity_mps = Vec3(0.2, 0.0, 0.0);
  c0.plant.sensors.enabled = true;
  c0.plant.sensors.gyro_sigma_radps = 0.01;
  c0.plant.sensors.attitude_sigma_rad = 0.005;
  c0.plant.sensors.gyro_bias_walk_radps_sqrt_s = 0.002;
  c0.plant.sensors.seed = 31337;
  for (int N : {1, 7, 25}) {
    Config cN = c0;
    cN.plant.sensors.delay_samples = N;
    const auto a = Samples(c0), b = Samples(cN);
    ASSERT_EQ(a.size(), b.size());
    const RigidBodyState x0 = a.front().x;  // the initial state
    long noisy = 0;
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_TRUE(SameBits(a[k].x, b[k].x)) << "the true motion changed at " << k;
      if (!SameBits(a[k].plant.measured, a[k].x)) ++noisy;
      if (static_cast<int>(k) < N)
        ASSERT_TRUE(SameBits(b[k].plant.measured, x0)) << "N " << N << " k " << k;
      else
        ASSERT_TRUE(SameBits(b[k].plant.measured, a[k - N].plant.measured))
            << "N " << N << " k " << k;
    }
    EXPECT_EQ(noisy, static_cast<long>(a.size()));  // the measurements really are noisy
  }
}

// The controller acts on the measurement: the PID with only k_d and a zero setpoint rate gives
// tau = -I-hat k_d w_seen (MODEL.md (35), (37)), w_seen the telemetry's delayed noisy rate.
TEST(PlantSensors, ControllerSeesTheMeasurement) {
  Config c = InertConfig(0.5);
  c.controllers.pid.kd = Vec3(2.0, 3.0, 4.0);
  c.scenario.initial.rates_radps = Vec3(0.3, -0.2, 0.5);
  c.plant.sensors.enabled = true;
  c.plant.sensors.gyro_sigma_radps = 0.05;
  c.plant.sensors.delay_samples = 3;
  for (const ControlSample& s : Samples(c)) {
    const Vec3 expected =
        -kInertia.cwiseProduct(Vec3(2.0, 3.0, 4.0)).cwiseProduct(s.plant.measured.w_B_radps);
    ASSERT_LT((s.tau_B_Nm - expected).norm(), 1e-12) << s.t_s;
  }
}

// ---------------------------------------------------------------------------------------------
// PLANT.md 6: allocation and thrusters

// B = [d_i; r_i x d_i], by hand.
Eigen::MatrixXd ConfigurationMatrix(const std::vector<Thruster>& t) {
  Eigen::MatrixXd B(6, static_cast<Eigen::Index>(t.size()));
  for (size_t i = 0; i < t.size(); ++i) {
    B.col(static_cast<Eigen::Index>(i)).head<3>() = t[i].direction;
    B.col(static_cast<Eigen::Index>(i)).tail<3>() = t[i].position_m.cross(t[i].direction);
  }
  return B;
}

// PLANT.md 6's default layout written out from its text, not from default_thruster_layout().
std::vector<Thruster> Table1Layout() {
  const double c = std::cos(45.0 * kDegToRad), s = std::sin(45.0 * kDegToRad);
  auto t = [](Vec3 r, Vec3 d) {
    Thruster th;
    th.position_m = r;
    th.direction = d;
    th.min_N = -40.0;
    th.max_N = 50.0;
    th.time_constant_s = 0.05;
    return th;
  };
  // Bow pair (x = +0.18): d = (cos 45, -+sin 45, 0) for y = +-0.15; stern pair: (cos 45, +-sin 45, 0).
  return {t({0.18, 0.15, 0}, {c, -s, 0}),  t({0.18, -0.15, 0}, {c, s, 0}),
          t({-0.18, 0.15, 0}, {c, s, 0}),  t({-0.18, -0.15, 0}, {c, -s, 0}),
          t({0.16, 0, 0}, {0, 0, 1}),      t({-0.16, 0, 0}, {0, 0, 1})};
}

// Eight thrusters of rank 6: the four horizontal ones (X, Y, N) and four vertical ones at
// (+-0.16, +-0.12, 0) (Z, K = y f, M = -x f).
std::vector<Thruster> FullRankLayout() {
  std::vector<Thruster> t = Table1Layout();
  t.resize(4);  // the horizontal ones
  for (double x : {0.16, -0.16})
    for (double y : {0.12, -0.12}) {
      Thruster th;
      th.position_m = Vec3(x, y, 0.0);
      th.direction = Vec3::UnitZ();
      t.push_back(th);
    }
  return t;
}

std::vector<Thruster> Instant(std::vector<Thruster> t) {
  for (Thruster& th : t) {
    th.time_constant_s = 0.0;
    th.min_N = -1e6;
    th.max_N = 1e6;
  }
  return t;
}

std::vector<Wrench6> SomeWrenches() {
  std::vector<Wrench6> w;
  w.push_back((Wrench6() << 10, 0, 0, 0, 0, 0).finished());
  w.push_back((Wrench6() << 0, 0, 0, 1, 0, 0).finished());
  w.push_back((Wrench6() << 5, -3, 2, 4, -6, 7).finished());
  w.push_back((Wrench6() << -20, 8, -1, -0.5, 3, -2).finished());
  return w;
}

// The Moore-Penrose conditions, which define B^+ uniquely: B P B = B, P B P = P, (B P)^T = B P,
// (P B)^T = P B.
void ExpectPenrose(const Eigen::MatrixXd& B, const Eigen::MatrixXd& P) {
  const double tol = 1e-12 * (1.0 + B.norm() * P.norm() * B.norm());
  EXPECT_LT((B * P * B - B).norm(), tol);
  EXPECT_LT((P * B * P - P).norm(), 1e-12 * (1.0 + P.norm() * B.norm() * P.norm()));
  EXPECT_LT((B * P - (B * P).transpose()).norm(), tol);
  EXPECT_LT((P * B - (P * B).transpose()).norm(), tol);
}

TEST(PlantThrusters, DefaultLayoutIsTheDocumentedOne) {
  const auto mine = Table1Layout(), theirs = default_thruster_layout();
  ASSERT_EQ(theirs.size(), mine.size());
  for (size_t i = 0; i < mine.size(); ++i) {
    EXPECT_LT((theirs[i].position_m - mine[i].position_m).norm(), 1e-15) << i;
    EXPECT_LT((theirs[i].direction - mine[i].direction).norm(), 1e-15) << i;
    EXPECT_EQ(theirs[i].min_N, -40.0);
    EXPECT_EQ(theirs[i].max_N, 50.0);
    EXPECT_EQ(theirs[i].time_constant_s, 0.05);
  }
  EXPECT_LT((configuration_matrix(mine) - ConfigurationMatrix(mine)).norm(), 1e-15);
}

// PLANT.md 7: B B^+ w = w at full rank, and B^+ = B^T (B B^T)^-1 there.
TEST(PlantThrusters, FullRankLayoutReproducesEveryWrench) {
  const auto layout = FullRankLayout();
  const Eigen::MatrixXd B = ConfigurationMatrix(layout);
  const AllocationReport r = allocation_report(layout);
  EXPECT_EQ(r.thrusters, 8);
  EXPECT_EQ(r.rank, 6);
  EXPECT_TRUE(r.unreachable.empty());
  const ThrusterBank bank(layout, kDt_s);
  const Eigen::MatrixXd P = bank.pseudo_inverse();
  ASSERT_EQ(P.rows(), 8);
  ExpectPenrose(B, P);
  const Eigen::MatrixXd P_mine = B.transpose() * (B * B.transpose()).inverse();
  EXPECT_LT((P - P_mine).norm(), 1e-12 * P_mine.norm());
  ThrusterBank instant(Instant(layout), kDt_s);
  for (const Wrench6& w : SomeWrenches()) {
    EXPECT_LT((B * (P * w) - w).norm(), 1e-12 * w.norm());
    const Wrench6 achieved = instant.update(w);
    EXPECT_LT((achieved - w).norm(), 1e-12 * w.norm());
    EXPECT_LT((instant.thrust_N() - P_mine * w).norm(), 1e-12 * w.norm());
  }
}

// The default layout has no roll: rank 5, the unreachable direction +-(0,0,0,1,0,0). B^+ gives
// the least-squares wrench (B^T (B f - w) = 0) with the least-norm thrust (f orthogonal to the
// null space of B); since the reachable set is exactly {K = 0}, B f = w with K set to 0.
TEST(PlantThrusters, DefaultLayoutIsLeastSquaresLeastNormWithoutRoll) {
  const auto layout = Table1Layout();
  const Eigen::MatrixXd B = ConfigurationMatrix(layout);
  const AllocationReport r = allocation_report(layout);
  EXPECT_EQ(r.thrusters, 6);
  EXPECT_EQ(r.rank, 5);
  ASSERT_EQ(r.unreachable.size(), 1u);
  const Wrench6 e_K = (Wrench6() << 0, 0, 0, 1, 0, 0).finished();
  EXPECT_LT(std::min((r.unreachable[0] - e_K).norm(), (r.unreachable[0] + e_K).norm()), 1e-12)
      << r.unreachable[0].transpose();
  const Eigen::MatrixXd nullspace = Eigen::FullPivLU<Eigen::MatrixXd>(B).kernel();
  ASSERT_EQ(nullspace.cols(), 1);  // 6 thrusters, rank 5
  ASSERT_LT((B * nullspace).norm(), 1e-12);
  const ThrusterBank bank(layout, kDt_s);
  const Eigen::MatrixXd P = bank.pseudo_inverse();
  ExpectPenrose(B, P);
  ThrusterBank instant(Instant(layout), kDt_s);
  for (const Wrench6& w : SomeWrenches()) {
    const Eigen::VectorXd f = P * w;
    EXPECT_LT((B.transpose() * (B * f - w)).norm(), 1e-12 * w.norm());
    EXPECT_LT((nullspace.transpose() * f).norm(), 1e-12 * w.norm() * nullspace.norm());
    Wrench6 reachable = w;
    reachable[3] = 0.0;
    EXPECT_LT((B * f - reachable).norm(), 1e-12 * w.norm());
    const Wrench6 achieved = instant.update(w);
    EXPECT_LT((achieved - reachable).norm(), 1e-12 * w.norm());
    EXPECT_LT((instant.thrust_N() - f).norm(), 1e-12 * w.norm());
  }
}

// f_cmd = clip(B^+ w_d, f_min, f_max) per thruster, and at_limit says which were clipped.
TEST(PlantThrusters, CommandsAreClippedToTheirRange) {
  auto layout = Table1Layout();
  for (Thruster& t : layout) t.time_constant_s = 0.0;
  ThrusterBank bank(layout, kDt_s);
  const Eigen::MatrixXd P = ConfigurationMatrix(layout).completeOrthogonalDecomposition().pseudoInverse();
  const Wrench6 w = (Wrench6() << 150, 20, -60, 0, 12, -9).finished();
  bank.update(w);
  const Eigen::VectorXd f = P * w;
  int clipped = 0;
  for (int i = 0; i < 6; ++i) {
    const double expect = std::clamp(f[i], -40.0, 50.0);
    EXPECT_NEAR(bank.command_N()[i], expect, 1e-12) << i;
    EXPECT_NEAR(bank.thrust_N()[i], expect, 1e-12) << i;  // T = 0: instant
    EXPECT_EQ(bank.at_limit(static_cast<int>(i)), expect != f[i]) << i;
    clipped += expect != f[i];
  }
  EXPECT_GT(clipped, 0);
}

// PLANT.md 7: the exact first-order lag. A step demand f from F_-1 = 0 with T = 0.05 s sampled at
// T_c = 1 ms: F_k = f (1 - exp(-(k + 1) T_c / T)), so the 50th update (k = 49, the thrust held
// over [49 ms, 50 ms), i.e. the state of the lag at t = T) is f (1 - e^-1) = 63.2 % of f.
TEST(PlantThrusters, LagStepReaches63PercentAtT) {
  Thruster th;  // one thruster along x at the origin: B = e_1, B^+ = e_1^T
  th.time_constant_s = 0.05;
  th.min_N = -100.0;
  th.max_N = 100.0;
  ThrusterBank bank({th}, kDt_s);
  const double f = 30.0;
  const Wrench6 w = (Wrench6() << f, 0, 0, 0, 0, 0).finished();
  for (int k = 0; k < 200; ++k) {
    const Wrench6 achieved = bank.update(w);
    const double expected = f * (1.0 - std::exp(-(k + 1) * kDt_s / 0.05));
    ASSERT_NEAR(bank.thrust_N()[0], expected, 1e-12 * f) << k;
    ASSERT_NEAR(achieved[0], expected, 1e-12 * f) << k;
    if (k == 49) {
      EXPECT_NEAR(bank.thrust_N()[0] / f, 1.0 - std::exp(-1.0), 1e-12);
    }
  }
}

// Inside a run: the lag uses the control period T_c (here 2 ms, two physics steps), fed by the
// demanded surge force X_k: F_k = X_k + (F_k-1 - X_k) exp(-T_c / T), and the plant feels B F_k
// (achieved force (F_k, 0, 0)).
TEST(PlantThrusters, SimulationLagsAtTheControlPeriod) {
  Config c;
  c.physics.contacts = false;
  c.scenario.duration_s = 0.5;
  c.controllers.rate_hz = 500.0;
  c.plant.actuators.model = ActuatorModel::kThrusters;
  Thruster th;
  th.time_constant_s = 0.05;
  th.min_N = -100.0;
  th.max_N = 100.0;
  c.plant.actuators.thrusters = {th};
  const double a = std::exp(-2e-3 / 0.05);
  double F = 0.0;
  const auto s = Samples(c);
  ASSERT_EQ(s.size(), 250u);
  for (const ControlSample& x : s) {
    const double X = std::clamp(x.f_B_N.x(), -100.0, 100.0);
    F = X + (F - X) * a;
    ASSERT_NEAR(x.plant.thrust_N[0], F, 1e-12) << x.t_s;
    ASSERT_NEAR(x.plant.f_achieved_B_N.x(), F, 1e-12) << x.t_s;
    ASSERT_EQ(x.plant.tau_achieved_B_Nm, Vec3::Zero());
  }
  EXPECT_GT(s.back().plant.thrust_N[0], 1.0);
}

// Inside a run with the default layout made instant and wide: the achieved wrench is the
// demanded one without its roll component (B B^+ projects onto {K = 0}), and the demanded torque
// is the controller's before any clipping (PLANT.md 6): with the controller's limit lowered to
// 1 N m, the first sample's demand is the PID's unclipped -I-hat k_p vee(R - R^T) (MODEL.md
// (33), (34), (37) at R_d = I, w = 0, Omega_i = 0), larger than 1 N m.
TEST(PlantThrusters, SimulationAchievesTheDemandWithoutRoll) {
  Config c;
  c.physics.contacts = false;
  c.scenario.duration_s = 1.0;
  c.scenario.initial.euler_deg = Vec3(8.0, -5.0, 10.0);
  c.controllers.torque_limit_Nm = 1.0;
  c.plant.actuators.model = ActuatorModel::kThrusters;
  c.plant.actuators.thrusters = Instant(Table1Layout());
  const auto samples = Samples(c);
  const Mat3 R0 = ZyxQuat(8.0 * kDegToRad, -5.0 * kDegToRad, 10.0 * kDegToRad).toRotationMatrix();
  const Mat3 skew = R0 - R0.transpose();
  const Vec3 tau0 = -kInertia.cwiseProduct(c.controllers.pid.kp)
                         .cwiseProduct(Vec3(skew(2, 1), skew(0, 2), skew(1, 0)));
  EXPECT_LT((samples.front().plant.tau_demanded_B_Nm - tau0).norm(), 1e-12)
      << samples.front().plant.tau_demanded_B_Nm.transpose() << " vs " << tau0.transpose();
  EXPECT_GT(tau0.cwiseAbs().maxCoeff(), 1.0);
  double roll_demand = 0.0;
  for (const ControlSample& s : samples) {
    const Vec3& d = s.plant.tau_demanded_B_Nm;
    roll_demand = std::max(roll_demand, std::abs(d.x()));
    ASSERT_LT((s.plant.tau_achieved_B_Nm - Vec3(0.0, d.y(), d.z())).norm(), 1e-9) << s.t_s;
    ASSERT_LT((s.plant.f_achieved_B_N - Vec3(s.f_B_N.x(), 0.0, 0.0)).norm(), 1e-9) << s.t_s;
  }
  EXPECT_GT(roll_demand, 0.1);  // the controller asked for roll and did not get it
}

// ---------------------------------------------------------------------------------------------
// Reproducibility and the all-off default

Config NoisyConfig(uint64_t sensor_seed, uint64_t current_seed, uint64_t disturbance_seed) {
  Config c;
  c.physics.contacts = false;
  c.scenario.duration_s = 2.0;
  c.plant.sensors.enabled = true;
  c.plant.sensors.gyro_sigma_radps = 0.01;
  c.plant.sensors.attitude_sigma_rad = 0.005;
  c.plant.sensors.gyro_bias_walk_radps_sqrt_s = 0.001;
  c.plant.sensors.delay_samples = 2;
  c.plant.sensors.seed = sensor_seed;
  c.plant.current.enabled = true;
  c.plant.current.velocity_ned_mps = Vec3(0.2, 0.0, 0.0);
  c.plant.current.gauss_markov = {0.1, 1.0, current_seed};
  c.plant.disturbance.random = {2.0, 0.5, disturbance_seed};
  c.plant.hydrostatics.enabled = true;
  c.plant.added_mass.enabled = true;
  return c;
}

// Same seeds, bitwise equal samples; each seed on its own changes its part.
TEST(PlantReproducibility, SameSeedSameSamplesDifferentSeedDifferent) {
  const auto a = Samples(NoisyConfig(1, 2, 3)), b = Samples(NoisyConfig(1, 2, 3));
  EXPECT_EQ(FirstDifference(a, b), -1);
  // The random parts really vary.
  EXPECT_NE(a[10].plant.v_current_N_mps, a[500].plant.v_current_N_mps);
  EXPECT_NE(a[10].plant.tau_disturbance_B_Nm, a[500].plant.tau_disturbance_B_Nm);
  const auto s = Samples(NoisyConfig(4, 2, 3));
  EXPECT_NE(a[100].plant.measured.w_B_radps, s[100].plant.measured.w_B_radps);
  EXPECT_EQ(a[100].plant.v_current_N_mps, s[100].plant.v_current_N_mps);  // not the current
  const auto cu = Samples(NoisyConfig(1, 5, 3));
  EXPECT_NE(a[100].plant.v_current_N_mps, cu[100].plant.v_current_N_mps);
  EXPECT_EQ(a[100].plant.tau_disturbance_B_Nm, cu[100].plant.tau_disturbance_B_Nm);
  const auto di = Samples(NoisyConfig(1, 2, 6));
  EXPECT_NE(a[100].plant.tau_disturbance_B_Nm, di[100].plant.tau_disturbance_B_Nm);
  EXPECT_EQ(a[100].plant.v_current_N_mps, di[100].plant.v_current_N_mps);
  EXPECT_NE(FirstDifference(a, s), -1);
  EXPECT_NE(FirstDifference(a, cu), -1);
  EXPECT_NE(FirstDifference(a, di), -1);
}

// PLANT.md 7: every part off computes what MODEL.md's plant does. (1) A default config and one
// whose plant parts carry non-default values but are switched off give bitwise equal samples.
// (2) Both equal a loop written here from MODEL.md alone: controller on the true state, torque
// held, surge force, rk4_step without a plant.
TEST(PlantAllOff, DisabledPartsChangeNothing) {
  Config base;
  base.scenario.duration_s = 6.0;  // across the first step at 5 s
  Config off = base;
  PlantConfig& p = off.plant;
  p.hydrostatics = {false, 100.0, ValueSource::kExplicit, Vec3(0.01, 0.02, -0.05)};
  p.added_mass = {false, Vec3(1, 2, 3), Vec3(0.1, 0.2, 0.3)};
  p.current = {false, Vec3(0.5, 0.5, 0.0), {0.2, 1.0, 9}};
  p.disturbance = DisturbanceConfig{};  // "off" is empty
  p.sensors.enabled = false;
  p.sensors.gyro_sigma_radps = 0.1;
  p.sensors.attitude_sigma_rad = 0.1;
  p.sensors.delay_samples = 5;
  p.actuators.model = ActuatorModel::kTorqueBox;
  p.actuators.thrusters = FullRankLayout();
  ASSERT_FALSE(p.physics_on());
  const auto a = Samples(base), b = Samples(off);
  ASSERT_EQ(a.size(), 6000u);
  EXPECT_EQ(FirstDifference(a, b), -1);

  Config c = base;
  c.physics.contacts = false;
  const auto sim = Samples(c);
  const auto sim_contacts_off_plant = [&] {
    Config d = off;
    d.physics.contacts = false;
    return Samples(d);
  }();
  EXPECT_EQ(FirstDifference(sim, sim_contacts_off_plant), -1);
  // The vehicle stays far from the walls: with and without contacts the same.
  for (size_t k = 0; k < a.size(); ++k) ASSERT_TRUE(SameBits(a[k].x, sim[k].x)) << k;

  RigidBodyState x = initial_state(c.scenario);
  SetpointSchedule schedule(c.scenario.schedule, c.scenario.smoothing, x.q_NB);
  auto controller = make_controller(c.controller, c.controllers);
  BodyWrench u;
  const long n = std::lround(c.scenario.duration_s / c.physics.dt_s);
  size_t j = 0;
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * c.physics.dt_s;
    if (k % c.control_ratio() == 0) {
      const SetpointSample sp = schedule.at(t);
      u.tau_B_Nm = controller->update(x, sp.attitude, c.control_period_s());
      u.f_B_N = surge_force_B(c.vehicle, sp.u_d_mps, x.v_B_mps.x());
      ASSERT_LT(j, sim.size());
      ASSERT_TRUE(SameBits(sim[j].x, x)) << "sample " << j;
      ASSERT_TRUE(SameBits(sim[j].tau_B_Nm, u.tau_B_Nm)) << "sample " << j;
      ++j;
    }
    x = rk4_step(c.vehicle, x, u, nullptr, c.tank.contact, c.physics.dt_s);
  }
  EXPECT_EQ(j, sim.size());
}

}  // namespace
}  // namespace auvtune::engine
