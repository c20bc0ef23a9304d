// Tests of the rigid-body dynamics (engine/dynamics.hpp) against closed forms of MODEL.md
// "Rigid-body dynamics" ((4), (5) with X-bar = 0) and Table 3's disturbance torque. Each test
// zeroes the terms that its closed form leaves out, so that a wrong sign, a missing factor or a
// lost term in rk4_step shows up as a number.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "dynamics.hpp"

#include "lossless_vehicle.hpp"

namespace auvtune::engine {
namespace {

constexpr double kDt_s = 1e-3;  // the default physics step (MODEL.md "Actuation and sampling")


double RotationalEnergy_J(const VehicleConfig& v, const Vec3& w_B_radps) {
  return 0.5 * w_B_radps.dot(v.inertia_kgm2.cwiseProduct(w_B_radps));
}

// Angular momentum about the centre of mass, body frame: h_B = I w.
Vec3 AngularMomentum_B(const VehicleConfig& v, const Vec3& w_B_radps) {
  return v.inertia_kgm2.cwiseProduct(w_B_radps);
}

// Steps `n` times with a constant actuator wrench and no contacts.
RigidBodyState Integrate(const VehicleConfig& v, RigidBodyState x, const BodyWrench& u, long n,
                         double dt_s = kDt_s) {
  const ContactConfig no_contacts;
  for (long k = 0; k < n; ++k) x = rk4_step(v, x, u, nullptr, no_contacts, dt_s);
  return x;
}

struct SpinDrift {
  double energy_rel = 0.0;     // max |T - T0| / T0
  double h_norm_rel = 0.0;     // max ||I w| - |I w0|| / |I w0|
  double h_world_rel = 0.0;    // max |R I w - R0 I w0| / |I w0|
  double quat_norm_abs = 0.0;  // max ||q| - 1|
  double w_change_rel = 0.0;   // max |w - w0| / |w0|: shows the motion is not trivial
};

// Torque-free rotation (Euler's equations, (5) with tau = 0): the energy, |h| and the world-frame
// momentum R h_B are invariants of the exact flow; RK4 at 1 ms must hold them to 1e-9.
SpinDrift TorqueFreeSpin(const Vec3& w0_B_radps, double duration_s) {
  const VehicleConfig v = LosslessVehicle();
  const ContactConfig no_contacts;
  RigidBodyState x;
  x.q_NB = Quat(Eigen::AngleAxisd(0.4, Vec3(1, -2, 0.5).normalized()));  // generic start
  x.w_B_radps = w0_B_radps;
  const double T0_J = RotationalEnergy_J(v, w0_B_radps);
  const Vec3 h0_B = AngularMomentum_B(v, w0_B_radps);
  const Vec3 h0_N = x.q_NB.toRotationMatrix() * h0_B;
  SpinDrift d;
  const long n = std::lround(duration_s / kDt_s);
  for (long k = 0; k < n; ++k) {
    x = rk4_step(v, x, BodyWrench{}, nullptr, no_contacts, kDt_s);
    const Vec3 h_B = AngularMomentum_B(v, x.w_B_radps);
    d.energy_rel =
        std::max(d.energy_rel, std::abs(RotationalEnergy_J(v, x.w_B_radps) - T0_J) / T0_J);
    d.h_norm_rel = std::max(d.h_norm_rel, std::abs(h_B.norm() - h0_B.norm()) / h0_B.norm());
    d.h_world_rel =
        std::max(d.h_world_rel, (x.q_NB.toRotationMatrix() * h_B - h0_N).norm() / h0_B.norm());
    d.quat_norm_abs = std::max(d.quat_norm_abs, std::abs(x.q_NB.norm() - 1.0));
    d.w_change_rel =
        std::max(d.w_change_rel, (x.w_B_radps - w0_B_radps).norm() / w0_B_radps.norm());
  }
  return d;
}

TEST(DynamicsTorqueFree, AsymmetricSpinConservesEnergyAndMomentum) {
  const SpinDrift d = TorqueFreeSpin(Vec3(1.0, 0.3, -0.7), 10.0);
  EXPECT_LT(d.energy_rel, 1e-9);
  EXPECT_LT(d.h_norm_rel, 1e-9);
  EXPECT_LT(d.h_world_rel, 1e-9);
  EXPECT_LT(d.quat_norm_abs, 1e-12);
  // The body rates must actually move (w x I w != 0), or the test proves nothing.
  EXPECT_GT(d.w_change_rel, 0.1);
}

TEST(DynamicsTorqueFree, SpinNearIntermediateAxisConservesEnergyAndMomentum) {
  // I = diag(0.2568, 0.3841, 0.3716): z is the intermediate axis, the unstable one (tennis
  // racket). The perturbation grows at w_z sqrt((Izz - Ixx)(Iyy - Izz) / (Ixx Iyy)) ~ 0.48 /s
  // here, so within 10 s the body tumbles, the hardest case for the integrator.
  const SpinDrift d = TorqueFreeSpin(Vec3(0.05, 0.05, 4.0), 10.0);
  EXPECT_LT(d.energy_rel, 1e-9);
  EXPECT_LT(d.h_norm_rel, 1e-9);
  EXPECT_LT(d.h_world_rel, 1e-9);
  EXPECT_LT(d.quat_norm_abs, 1e-12);
  // The tumble swings the rate vector far from w0 (|w - w0| about 1.6 |w0| here).
  EXPECT_GT(d.w_change_rel, 1.0);
}

// Attitude after `duration_s` of torque-free spin from a fixed generic start, stepped at dt_s.
Quat SpinAttitude(double dt_s, double duration_s) {
  const VehicleConfig v = LosslessVehicle();
  RigidBodyState x;
  x.w_B_radps = Vec3(5.0, 1.5, -3.5);
  return Integrate(v, x, BodyWrench{}, std::lround(duration_s / dt_s), dt_s).q_NB;
}

TEST(DynamicsTorqueFree, Rk4IsFourthOrder) {
  // Halving dt must cut the attitude error by 2^4 = 16 (against a dt / 16 reference): a stage
  // evaluated at the wrong time or with a wrong weight drops the order to 2 or 1.
  const double duration_s = 2.0;
  const Quat q_ref = SpinAttitude(0.5e-3, duration_s);
  const double e8 = geodesic_angle(SpinAttitude(8e-3, duration_s), q_ref);
  const double e4 = geodesic_angle(SpinAttitude(4e-3, duration_s), q_ref);
  const double e2 = geodesic_angle(SpinAttitude(2e-3, duration_s), q_ref);
  EXPECT_GT(e8 / e4, 12.0);
  EXPECT_LT(e8 / e4, 20.0);
  EXPECT_GT(e4 / e2, 12.0);
  EXPECT_LT(e4 / e2, 20.0);
}

// rk4_step renormalises after each step; this guards that, at high rates over 200 s.
TEST(DynamicsTorqueFree, QuaternionStaysUnitOverALongRun) {
  const VehicleConfig v = LosslessVehicle();
  const ContactConfig no_contacts;
  RigidBodyState x;
  x.w_B_radps = Vec3(3.0, -2.0, 4.0);
  double worst = 0.0;
  for (long k = 0; k < 200000; ++k) {  // 200 s
    x = rk4_step(v, x, BodyWrench{}, nullptr, no_contacts, kDt_s);
    worst = std::max(worst, std::abs(x.q_NB.norm() - 1.0));
  }
  EXPECT_LT(worst, 1e-12);
}

// Single-axis damped spin-down, (5) with Table 3's torque and w = (w, 0, 0) (so w x I w = 0):
// I dw/dt = -(a |w| w + b w). For w > 0 the Bernoulli equation has the closed form
// w(t) = b / ((a + b / w0) e^{b t / I} - a); the odd symmetry gives w(-w0, t) = -w(w0, t).
double SpinDown_radps(double I, double a, double b, double w0, double t) {
  const double s = w0 < 0.0 ? -1.0 : 1.0;
  const double w0_abs = std::abs(w0);
  return s * b / ((a + b / w0_abs) * std::exp(b * t / I) - a);
}

TEST(DynamicsDamping, SingleAxisSpinDownMatchesClosedForm) {
  const VehicleConfig v;  // Table 3's a_i, b_i
  for (int axis = 0; axis < 3; ++axis) {
    for (double w0_radps : {2.0, -2.0, 0.3}) {
      RigidBodyState x;
      x.w_B_radps[axis] = w0_radps;
      const double I = v.inertia_kgm2[axis];
      const double a = v.damping_quadratic_Nms2[axis], b = v.damping_linear_Nms[axis];
      long step = 0;
      double worst_rel = 0.0;
      for (double t_check_s : {0.1, 0.5, 1.0, 2.0, 5.0}) {
        const long n_to = std::lround(t_check_s / kDt_s);
        x = Integrate(v, x, BodyWrench{}, n_to - step);
        step = n_to;
        const double w_exact = SpinDown_radps(I, a, b, w0_radps, t_check_s);
        const double rel = std::abs(x.w_B_radps[axis] - w_exact) / std::abs(w_exact);
        worst_rel = std::max(worst_rel, rel);
        EXPECT_LT(rel, 1e-9) << "axis " << axis << " w0 " << w0_radps << " t " << t_check_s;
        // Off-axis rates stay exactly zero: the damping is per axis (Table 3).
        for (int j = 0; j < 3; ++j) {
          if (j != axis) {
            EXPECT_EQ(x.w_B_radps[j], 0.0);
          }
        }
      }
    }
  }
}

TEST(DynamicsTorque, ConstantTorqueFromRestGivesUniformAngularAcceleration) {
  const VehicleConfig v = LosslessVehicle();
  const double tau_Nm = 0.1;
  for (int axis = 0; axis < 3; ++axis) {
    BodyWrench u;
    u.tau_B_Nm[axis] = tau_Nm;
    const double I = v.inertia_kgm2[axis];
    RigidBodyState x;
    long step = 0;
    for (double t_s : {0.5, 1.0, 2.0}) {
      const long n_to = std::lround(t_s / kDt_s);
      x = Integrate(v, x, u, n_to - step);
      step = n_to;
      // (5) about a principal axis from rest: w = tau / I t.
      EXPECT_NEAR(x.w_B_radps[axis], tau_Nm / I * t_s, 1e-12 * tau_Nm / I * t_s);
      // Rotation angle tau / (2 I) t^2 (< pi over 2 s for tau = 0.1 Nm) about the same axis.
      const double angle_expected_rad = tau_Nm / (2.0 * I) * t_s * t_s;
      const Eigen::AngleAxisd aa(x.q_NB);
      const double angle_rad = aa.angle() * (aa.axis()[axis] < 0.0 ? -1.0 : 1.0);
      EXPECT_NEAR(angle_rad, angle_expected_rad, 1e-10);
      EXPECT_NEAR(std::abs(aa.axis()[axis]), 1.0, 1e-12);
      // No translation is induced.
      EXPECT_EQ(x.p_N_m.norm(), 0.0);
    }
  }
}

TEST(DynamicsTranslation, ConstantBodyForceWithoutDragOrRotation) {
  const VehicleConfig v = LosslessVehicle();
  BodyWrench u;
  u.f_B_N = Vec3(8.0, -4.0, 2.0);
  // A fixed attitude (no rotation): p_N = R F / (2 M) t^2 and v_B = F / M t.
  RigidBodyState x;
  x.q_NB = Quat(Eigen::AngleAxisd(0.7, Vec3::UnitZ()));
  const Mat3 R_NB = x.q_NB.toRotationMatrix();
  const double t_s = 3.0;
  x = Integrate(v, x, u, std::lround(t_s / kDt_s));
  const Vec3 p_expected_N_m = R_NB * u.f_B_N / (2.0 * v.mass_kg) * t_s * t_s;
  EXPECT_LT((x.p_N_m - p_expected_N_m).norm(), 1e-12 * p_expected_N_m.norm());
  EXPECT_LT((x.v_B_mps - u.f_B_N / v.mass_kg * t_s).norm(), 1e-12);
  EXPECT_LT((x.q_NB.coeffs() - Quat(R_NB).coeffs()).norm(), 1e-15);
}

TEST(DynamicsTranslation, LinearDragDecaysExponentially) {
  // Only D_l on: M dv/dt = -D_l v per axis, v(t) = v0 e^{-D_l t / M}.
  VehicleConfig v = LosslessVehicle();
  v.drag_linear_Nspm = Vec3(5.0, 10.0, 10.0);
  RigidBodyState x;
  x.v_B_mps = Vec3(1.0, -0.5, 0.25);
  const double t_s = 2.0;
  const Vec3 v0 = x.v_B_mps;
  x = Integrate(v, x, BodyWrench{}, std::lround(t_s / kDt_s));
  for (int i = 0; i < 3; ++i) {
    const double v_exact = v0[i] * std::exp(-v.drag_linear_Nspm[i] * t_s / v.mass_kg);
    EXPECT_NEAR(x.v_B_mps[i], v_exact, 1e-12 * std::abs(v0[i]));
  }
}

TEST(DynamicsForces, SurgeForceHoldsTheDesiredSpeed) {
  const VehicleConfig v;
  for (double u_d_mps : {0.0, 0.4, 1.5, -0.8}) {
    // At u = u_d the surge force cancels the drag exactly: zero net force at steady state.
    const Vec3 f_B_N = surge_force_B(v, u_d_mps, u_d_mps);
    const Vec3 drag_B_N = drag_force_B(v, Vec3(u_d_mps, 0.0, 0.0));
    EXPECT_LT((f_B_N + drag_B_N).norm(), 1e-14) << "u_d " << u_d_mps;
    EXPECT_EQ(f_B_N.y(), 0.0);
    EXPECT_EQ(f_B_N.z(), 0.0);
    // And the proportional term is k_u (u_d - u) (MODEL.md "Translation").
    for (double u_mps : {u_d_mps - 0.3, u_d_mps + 0.2}) {
      EXPECT_NEAR(surge_force_B(v, u_d_mps, u_mps).x() - f_B_N.x(),
                  v.surge_gain_Nspm * (u_d_mps - u_mps), 1e-12);
    }
  }
  // Hand value at u_d = 0.4: D_l u + D_q u |u| = 5 * 0.4 + 20 * 0.16 = 5.2 N.
  EXPECT_NEAR(surge_force_B(v, 0.4, 0.4).x(), 5.2, 1e-14);
}

TEST(DynamicsForces, SurgeHoldsSteadySpeedInTheIntegrator) {
  // Closed loop through rk4_step: starting at u_d with the matching surge force, u stays put.
  const VehicleConfig v;
  RigidBodyState x;
  x.v_B_mps = Vec3(0.4, 0.0, 0.0);
  BodyWrench u;
  u.f_B_N = surge_force_B(v, 0.4, 0.4);
  x = Integrate(v, x, u, 5000);
  EXPECT_NEAR(x.v_B_mps.x(), 0.4, 1e-12);
  EXPECT_NEAR(x.p_N_m.x(), 0.4 * 5.0, 1e-10);
}

TEST(DynamicsForces, DisturbanceTorqueIsOddAndDissipative) {
  const VehicleConfig v;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 w_B_radps(u(rng), u(rng), u(rng));
    const Vec3 dtau_B_Nm = disturbance_torque_B(v, w_B_radps);
    EXPECT_LT((disturbance_torque_B(v, -w_B_radps) + dtau_B_Nm).norm(), 4e-15);
    EXPECT_LT(w_B_radps.dot(dtau_B_Nm), 0.0);
    // Per axis it opposes the rotation (Table 3, odd-symmetric reading).
    for (int i = 0; i < 3; ++i) EXPECT_LT(w_B_radps[i] * dtau_B_Nm[i], 0.0);
  }
  // Hand value, roll: -(0.29 * |-2| * (-2) + 0.291 * (-2)) = 1.742 Nm.
  EXPECT_NEAR(disturbance_torque_B(v, Vec3(-2.0, 0.0, 0.0)).x(), 1.742, 1e-14);
  EXPECT_EQ(disturbance_torque_B(v, Vec3::Zero()), Vec3::Zero());
}

TEST(DynamicsForces, DragIsOddAndDissipative) {
  const VehicleConfig v;
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int k = 0; k < 1000; ++k) {
    const Vec3 v_B_mps(u(rng), u(rng), u(rng));
    const Vec3 f_B_N = drag_force_B(v, v_B_mps);
    EXPECT_LT((drag_force_B(v, -v_B_mps) + f_B_N).norm(), 1e-14);
    EXPECT_LT(v_B_mps.dot(f_B_N), 0.0);
  }
}

TEST(DynamicsEnergy, KineticEnergyOfKnownState) {
  const VehicleConfig v;
  RigidBodyState x;
  x.v_B_mps = Vec3(0.5, 0.0, 0.0);
  x.w_B_radps = Vec3(0.0, 1.0, 0.0);
  // 1/2 M u^2 + 1/2 I_yy q^2 = 0.5 * 16 * 0.25 + 0.5 * 0.3841.
  EXPECT_NEAR(kinetic_energy_J(v, x), 2.0 + 0.19205, 1e-14);
}

TEST(DynamicsEnergy, DampedMotionLosesEnergyMonotonically) {
  // With Table 3's damping and the assumed drag on, and no actuation, the kinetic energy of a
  // coupled 6-DOF motion must never grow (the dissipative reading of Table 3).
  const VehicleConfig v;
  const ContactConfig no_contacts;
  RigidBodyState x;
  x.v_B_mps = Vec3(0.8, -0.3, 0.2);
  x.w_B_radps = Vec3(1.0, 0.3, -0.7);
  double E_prev_J = kinetic_energy_J(v, x);
  const double E0_J = E_prev_J;
  for (int k = 0; k < 5000; ++k) {
    x = rk4_step(v, x, BodyWrench{}, nullptr, no_contacts, kDt_s);
    const double E_J = kinetic_energy_J(v, x);
    ASSERT_LE(E_J, E_prev_J) << "step " << k;
    E_prev_J = E_J;
  }
  EXPECT_LT(E_prev_J, 0.1 * E0_J);
}

}  // namespace
}  // namespace auvtune::engine
