// Tests of the two attitude controllers (engine/pid_controller.hpp, adaptive_controller.hpp):
// one-step values against MODEL.md's formulas written out by hand here ((33)-(37) for the
// intrinsic PID, (8)-(14) and (39) for the adaptive one), hemisphere invariance, closed-loop
// convergence over a grid of start and goal attitudes (after PX4's AttitudeControlTest, STYLE.md
// 9), the saturation and projection bounds, and the two switches that keep the paper's printed
// readings (error_frame, regressor).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "adaptive_controller.hpp"
#include "pid_controller.hpp"
#include "runner.hpp"
#include "simulation.hpp"

namespace auvtune::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kDt_s = 1e-3;            // default control and physics period
constexpr double kTorqueLimit_Nm = 50.0;  // MODEL.md "Actuation": +-50 Nm per axis

// ---------------------------------------------------------------------------------------------
// Hand-written pieces of MODEL.md, independent of the engine (only Eigen primitives).

Mat3 RotX(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 RotY(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 RotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
// R = Rz(psi) Ry(theta) Rx(phi), degrees in.
Mat3 ZyxDeg(double roll_deg, double pitch_deg, double yaw_deg) {
  return RotZ(yaw_deg * kDegToRad) * RotY(pitch_deg * kDegToRad) * RotX(roll_deg * kDegToRad);
}

// Skew part read as [A32, A13, A21] (MODEL.md "vee").
Vec3 SkewVector(const Mat3& A) { return Vec3(A(2, 1), A(0, 2), A(1, 0)); }

// Hamilton product of scalar-first quaternions [w, x, y, z].
Eigen::Vector4d Hamilton(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  const double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  const double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  const double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  const double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  return Eigen::Vector4d(w, x, y, z);
}
Eigen::Vector4d WxyzOf(const Quat& q) { return Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()); }

Vec3 Clip(const Vec3& v, double limit) { return v.cwiseMax(-limit).cwiseMin(limit); }

struct PidExpected {
  Vec3 eta_E, omega_e, d_omega_i, tau_unsat_Nm;
};

// (33)-(37) for a given integrator state, from rotation matrices.
PidExpected HandPid(const PidGains& g, const Mat3& R_NB, const Mat3& R_ND, const Vec3& w_B,
                    const Vec3& w_D, const Vec3& omega_i) {
  PidExpected out;
  const Mat3 E = R_ND.transpose() * R_NB;     // (33)
  out.eta_E = SkewVector(E - E.transpose());  // (34), body form
  out.omega_e = w_B - E.transpose() * w_D;    // (35)
  const Vec3 T_u = -g.kp.cwiseProduct(out.eta_E) - g.kd.cwiseProduct(out.omega_e) -
                   g.ki.cwiseProduct(omega_i);  // (37)
  const Vec3& I = g.inertia_estimate_kgm2;
  out.tau_unsat_Nm = I.cwiseProduct(T_u);  // tau_2 = I-hat T^u
  const Vec3 inner = I.cwiseProduct(omega_i).cross(w_B) + I.cwiseProduct(w_B).cross(omega_i);
  out.d_omega_i = -0.5 * (w_B.cross(omega_i) - inner.cwiseQuotient(I)) + out.eta_E;  // (36)
  return out;
}

struct AdaptiveExpected {
  Vec3 g_tilde, S, tau_unsat_Nm;
  Eigen::Matrix<double, 3, 6> Phi;
  Vec6 theta_next;
};

// (8)-(14) with the reference-rate regressor (39), from quaternions and matrices.
AdaptiveExpected HandAdaptive(const AdaptiveGains& g, const Quat& q_NB, const Quat& q_ND,
                              const Vec3& w_B, const Vec3& w_D, const Vec3& dw_D,
                              const Vec6& theta_hat, double dt_s) {
  AdaptiveExpected out;
  Eigen::Vector4d conj_q = WxyzOf(q_NB);
  conj_q.tail<3>() *= -1.0;
  Eigen::Vector4d qt = Hamilton(conj_q, WxyzOf(q_ND));  // q~ = q^* (x) q_d
  if (qt[0] < 0.0) qt = -qt;                            // shortest rotation
  out.g_tilde = qt.tail<3>();                           // (8)
  const Mat3 Et = q_NB.toRotationMatrix().transpose() * q_ND.toRotationMatrix();  // E^T = R^T R_d
  const Vec3 w_d_B = Et * w_D;
  const Vec3 w_tilde = w_d_B - w_B;  // (9)
  const Vec3 Lg = g.lambda.cwiseProduct(out.g_tilde);
  out.S = w_tilde + Lg;  // (10)
  const Vec3 w_r = w_d_B + Lg;
  // dg~/dt = 1/2 (w~ I - [g~]x) w~, with w~ the scalar part of q~.
  const Vec3 dg = 0.5 * (qt[0] * w_tilde - out.g_tilde.cross(w_tilde));
  const Vec3 dw_r = Et * dw_D - w_B.cross(w_d_B) + g.lambda.cwiseProduct(dg);
  out.Phi.setZero();  // (39), reference reading
  out.Phi(0, 0) = dw_r.x();
  out.Phi(0, 1) = std::abs(w_r.x()) * w_r.x();
  out.Phi(1, 2) = dw_r.y();
  out.Phi(1, 3) = std::abs(w_r.y()) * w_r.y();
  out.Phi(2, 4) = dw_r.z();
  out.Phi(2, 5) = std::abs(w_r.z()) * w_r.z();
  out.tau_unsat_Nm = out.Phi * theta_hat + g.kd.cwiseProduct(out.S);  // (12)
  Vec6 th = theta_hat;
  for (int i = 0; i < 6; ++i) {
    th[i] += dt_s * g.gamma[i] * (out.Phi.col(i).dot(out.S));  // (14), forward Euler
    th[i] = std::min(std::max(th[i], 0.0), g.theta_max[i]);    // projection
  }
  out.theta_next = th;
  return out;
}

RigidBodyState StateOf(const Mat3& R_NB, const Vec3& w_B_radps) {
  RigidBodyState x;
  x.q_NB = Quat(R_NB);
  x.w_B_radps = w_B_radps;
  return x;
}

// ---------------------------------------------------------------------------------------------
// All-zero case.

TEST(ControllersZero, IdentityStateAndSetpointGiveExactlyZeroTorque) {
  IntrinsicPid pid(PidGains{}, kTorqueLimit_Nm);
  VehicleFixedAdaptive adaptive(AdaptiveGains{}, kTorqueLimit_Nm);
  const RigidBodyState x;  // identity, zero rates
  const AttitudeSetpoint sp;
  for (int k = 0; k < 3; ++k) {  // also after the states have been advanced
    EXPECT_EQ(pid.update(x, sp, kDt_s), Vec3::Zero());
    EXPECT_EQ(adaptive.update(x, sp, kDt_s), Vec3::Zero());
  }
  EXPECT_EQ(pid.telemetry().integrator_B, Vec3::Zero());
  EXPECT_EQ(adaptive.theta_hat(), Vec6::Zero());
  EXPECT_FALSE(pid.telemetry().saturated);
  EXPECT_FALSE(adaptive.telemetry().saturated);
}

// ---------------------------------------------------------------------------------------------
// One-step values.

TEST(PidOneStep, TenDegreesAboutBodyXMatchesClosedForm) {
  const PidGains g;
  IntrinsicPid pid(g, kTorqueLimit_Nm);
  const double alpha = 10.0 * kDegToRad;
  const Vec3 w_B(0.1, -0.2, 0.05);
  const RigidBodyState x = StateOf(RotX(alpha), w_B);
  const AttitudeSetpoint sp;  // R_d = I, w_d = 0

  const Vec3 tau_Nm = pid.update(x, sp, kDt_s);
  // With R_d = I and E = Rx(alpha): E - E^T = 2 sin(alpha) [e_x]x, so eta_E = (2 sin(alpha), 0,
  // 0) (34); Omega_e = w (35); Omega_i = 0; tau = I-hat (-k_p eta_E - k_d w) (37).
  const Vec3 eta_E(2.0 * std::sin(alpha), 0.0, 0.0);
  const Vec3& I = g.inertia_estimate_kgm2;
  const Vec3 tau_expected_Nm(I.x() * (-60.0 * eta_E.x() - 35.0 * 0.1), I.y() * (-35.0 * -0.2),
                             I.z() * (-25.0 * 0.05));
  EXPECT_LT((pid.telemetry().attitude_error_B - eta_E).norm(), 1e-12);
  EXPECT_LT((pid.telemetry().rate_error_B - w_B).norm(), 1e-12);
  EXPECT_LT((tau_Nm - tau_expected_Nm).norm(), 1e-12);
  // Hand numbers: -0.2568 * (120 sin 10 deg + 3.5) = -6.2499...; 0.3841 * 7 = 2.6887;
  // -0.3716 * 1.25 = -0.4645.
  EXPECT_NEAR(tau_Nm.x(), -0.2568 * (120.0 * std::sin(alpha) + 3.5), 1e-12);
  EXPECT_NEAR(tau_Nm.y(), 2.6887, 1e-12);
  EXPECT_NEAR(tau_Nm.z(), -0.4645, 1e-12);

  // After one update Omega_i = dt * (36) = dt * eta_E (the cross terms vanish at Omega_i = 0).
  // The telemetry shows the integrator used for the sample, so read it at the next update.
  pid.update(x, sp, kDt_s);
  EXPECT_LT((pid.telemetry().integrator_B - kDt_s * eta_E).norm(), 1e-15);
}

TEST(PidOneStep, GeneralStateWithMovingSetpointMatchesHandFormulas) {
  PidGains g;
  g.inertia_estimate_kgm2 = Vec3(0.3, 0.45, 0.33);  // I-hat != I, so (36)'s cross terms count
  IntrinsicPid pid(g, kTorqueLimit_Nm);
  const Mat3 R_ND = ZyxDeg(-5.0, 12.0, 35.0);
  AttitudeSetpoint sp;
  sp.q_ND = Quat(R_ND);
  sp.w_D_radps = Vec3(0.2, 0.1, -0.3);
  sp.dw_D_radps2 = Vec3(1.0, -0.5, 0.3);  // not used by the PID
  const std::array<RigidBodyState, 3> xs{StateOf(ZyxDeg(8.0, -4.0, 20.0), Vec3(0.4, -0.3, 0.25)),
                                         StateOf(ZyxDeg(7.0, -3.0, 22.0), Vec3(0.5, -0.2, 0.3)),
                                         StateOf(ZyxDeg(6.0, -1.0, 25.0), Vec3(0.6, 0.1, -0.2))};
  Vec3 omega_i = Vec3::Zero();
  for (const RigidBodyState& x : xs) {
    const PidExpected e =
        HandPid(g, x.q_NB.toRotationMatrix(), R_ND, x.w_B_radps, sp.w_D_radps, omega_i);
    const Vec3 tau_Nm = pid.update(x, sp, kDt_s);
    EXPECT_LT((pid.telemetry().integrator_B - omega_i).norm(), 1e-15);
    EXPECT_LT((pid.telemetry().attitude_error_B - e.eta_E).norm(), 1e-12);
    EXPECT_LT((pid.telemetry().rate_error_B - e.omega_e).norm(), 1e-12);
    EXPECT_LT((pid.telemetry().tau_unsat_B_Nm - e.tau_unsat_Nm).norm(), 1e-12);
    EXPECT_LT((tau_Nm - Clip(e.tau_unsat_Nm, kTorqueLimit_Nm)).norm(), 1e-12);
    omega_i += kDt_s * e.d_omega_i;  // forward Euler at the control period
  }
  // The cross terms of (36) moved the integrator away from the plain sum of dt * eta_E.
  Vec3 plain = Vec3::Zero();
  for (const RigidBodyState& x : xs) {
    const Mat3 E = R_ND.transpose() * x.q_NB.toRotationMatrix();
    plain += kDt_s * SkewVector(E - E.transpose());
  }
  pid.update(xs[2], sp, kDt_s);
  EXPECT_LT((pid.telemetry().integrator_B - omega_i).norm(), 1e-15);
  EXPECT_GT((omega_i - plain).norm(), 1e-9);
}

TEST(PidOneStep, PrintedNedErrorFrameIsRotatedBodyError) {
  // (34) as printed, vee(R R_d^T - R_d R^T) = R vee(E - E^T): the same error seen from NED.
  PidGains g;
  g.error_frame = ErrorFrame::kNed;
  IntrinsicPid pid(g, kTorqueLimit_Nm);
  const Mat3 R_NB = ZyxDeg(20.0, -10.0, 40.0), R_ND = ZyxDeg(0.0, 5.0, 10.0);
  AttitudeSetpoint sp;
  sp.q_ND = Quat(R_ND);
  pid.update(StateOf(R_NB, Vec3::Zero()), sp, kDt_s);
  const Vec3 eta_ned = SkewVector(R_NB * R_ND.transpose() - R_ND * R_NB.transpose());
  const Mat3 E = R_ND.transpose() * R_NB;
  EXPECT_LT((pid.telemetry().attitude_error_B - eta_ned).norm(), 1e-12);
  EXPECT_LT((eta_ned - R_NB * SkewVector(E - E.transpose())).norm(), 1e-12);
}

TEST(AdaptiveOneStep, TenDegreesAboutBodyXMatchesClosedForm) {
  const AdaptiveGains g;  // Theta-hat(0) = 0
  const double alpha = 10.0 * kDegToRad;
  const double s5 = std::sin(0.5 * alpha), c5 = std::cos(0.5 * alpha);
  bool some_clipped = false, some_adapted = false;
  // The second rate vector turns the roll inertia update negative, so the projection acts.
  for (const Vec3& w_B : {Vec3(0.1, -0.2, 0.05), Vec3(-0.5, -0.2, 0.05)}) {
    VehicleFixedAdaptive adaptive(g, kTorqueLimit_Nm);
    const RigidBodyState x = StateOf(RotX(alpha), w_B);
    const AttitudeSetpoint sp;
    const Vec3 tau_Nm = adaptive.update(x, sp, kDt_s);
    // q~ = q^* (x) 1 = (cos 5 deg, -sin 5 deg, 0, 0): g~ = (-sin 5 deg, 0, 0) (8); w_d = 0 so
    // w~ = -w (9) and S = -w + Lambda g~ (10); Theta-hat = 0 so tau = K_D S (12).
    const Vec3 g_tilde(-s5, 0.0, 0.0);
    const Vec3 w_tilde = -w_B;
    const Vec3 S(w_tilde.x() - 25.0 * s5, w_tilde.y(), w_tilde.z());
    EXPECT_LT((adaptive.telemetry().attitude_error_B - g_tilde).norm(), 1e-12);
    EXPECT_LT((adaptive.telemetry().rate_error_B - S).norm(), 1e-12);
    EXPECT_LT((tau_Nm - Vec3(20.0 * S.x(), 10.0 * S.y(), 10.0 * S.z())).norm(), 1e-12);

    // Theta-hat after one step = clip(Gamma Phi^T S dt) (14). w_r = Lambda g~ = (-25 s5, 0, 0);
    // dg~/dt = 1/2 (c5 w~ - g~ x w~) with g~ x w~ = (0, s5 w~_z, -s5 w~_y); dw_r = Lambda dg~.
    const Vec3 dg(0.5 * c5 * w_tilde.x(), 0.5 * (c5 * w_tilde.y() - s5 * w_tilde.z()),
                  0.5 * (c5 * w_tilde.z() + s5 * w_tilde.y()));
    const Vec3 dw_r(25.0 * dg.x(), 20.0 * dg.y(), 20.0 * dg.z());
    const double w_rx = -25.0 * s5;
    Vec6 theta_raw;
    theta_raw << 20.0 * dw_r.x() * S.x(), 20.0 * std::abs(w_rx) * w_rx * S.x(),
        15.0 * dw_r.y() * S.y(), 0.0, 15.0 * dw_r.z() * S.z(), 0.0;
    theta_raw *= kDt_s;
    const Vec6 theta_expected = theta_raw.cwiseMax(0.0).cwiseMin(g.theta_max);
    EXPECT_LT((adaptive.theta_hat() - theta_expected).norm(), 1e-12);
    some_clipped = some_clipped || theta_raw.minCoeff() < -1e-6;
    some_adapted = some_adapted || theta_raw.maxCoeff() > 1e-4;
  }
  // Not vacuous: some component adapted, and some went negative and was projected onto 0.
  EXPECT_TRUE(some_adapted);
  EXPECT_TRUE(some_clipped);
}

TEST(AdaptiveOneStep, GeneralStateWithMovingSetpointMatchesHandFormulas) {
  AdaptiveGains g;
  g.theta0 = g.theta_max / 4.0;  // the nominal Theta, inside the box
  VehicleFixedAdaptive adaptive(g, kTorqueLimit_Nm);
  AttitudeSetpoint sp;
  sp.q_ND = Quat(ZyxDeg(-5.0, 12.0, 35.0));
  sp.w_D_radps = Vec3(0.2, 0.1, -0.3);
  sp.dw_D_radps2 = Vec3(1.0, -0.5, 0.3);
  const std::array<RigidBodyState, 3> xs{StateOf(ZyxDeg(8.0, -4.0, 20.0), Vec3(0.4, -0.3, 0.25)),
                                         StateOf(ZyxDeg(7.0, -3.0, 22.0), Vec3(0.5, -0.2, 0.3)),
                                         StateOf(ZyxDeg(6.0, -1.0, 25.0), Vec3(0.6, 0.1, -0.2))};
  Vec6 theta = g.theta0;
  for (const RigidBodyState& x : xs) {
    const AdaptiveExpected e =
        HandAdaptive(g, x.q_NB, sp.q_ND, x.w_B_radps, sp.w_D_radps, sp.dw_D_radps2, theta, kDt_s);
    const Vec3 tau_Nm = adaptive.update(x, sp, kDt_s);
    EXPECT_LT((adaptive.telemetry().attitude_error_B - e.g_tilde).norm(), 1e-12);
    EXPECT_LT((adaptive.telemetry().rate_error_B - e.S).norm(), 1e-12);
    EXPECT_LT((adaptive.telemetry().tau_unsat_B_Nm - e.tau_unsat_Nm).norm(), 1e-12);
    EXPECT_LT((tau_Nm - Clip(e.tau_unsat_Nm, kTorqueLimit_Nm)).norm(), 1e-12);
    EXPECT_LT((adaptive.theta_hat() - e.theta_next).norm(), 1e-12);
    // The feed-forward Phi Theta-hat is not negligible here, so this checks (39) too.
    EXPECT_GT((e.Phi * theta).norm(), 1e-3);
    theta = e.theta_next;
  }
}

TEST(AdaptiveOneStep, DesiredRegressorUsesTheDesiredRates) {
  // (39) as printed: Phi from E^T w_d and its derivative only.
  AdaptiveGains g;
  g.regressor = Regressor::kDesired;
  g.theta0 = (Vec6() << 0.25, 0.3, 0.4, 0.5, 0.35, 0.3).finished();
  VehicleFixedAdaptive adaptive(g, kTorqueLimit_Nm);
  const Quat q_NB(ZyxDeg(8.0, -4.0, 20.0)), q_ND(ZyxDeg(-5.0, 12.0, 35.0));
  AttitudeSetpoint sp;
  sp.q_ND = q_ND;
  sp.w_D_radps = Vec3(0.2, 0.1, -0.3);
  sp.dw_D_radps2 = Vec3(1.0, -0.5, 0.3);
  RigidBodyState x;
  x.q_NB = q_NB;
  x.w_B_radps = Vec3(0.4, -0.3, 0.25);
  const Vec3 tau_Nm = adaptive.update(x, sp, kDt_s);
  const AdaptiveExpected ref =
      HandAdaptive(g, q_NB, q_ND, x.w_B_radps, sp.w_D_radps, sp.dw_D_radps2, g.theta0, kDt_s);
  const Mat3 Et = q_NB.toRotationMatrix().transpose() * q_ND.toRotationMatrix();
  const Vec3 rate = Et * sp.w_D_radps;
  const Vec3 accel = Et * sp.dw_D_radps2 - x.w_B_radps.cross(rate);
  Vec3 ff = Vec3::Zero();
  for (int i = 0; i < 3; ++i) {
    ff[i] = accel[i] * g.theta0[2 * i] + std::abs(rate[i]) * rate[i] * g.theta0[2 * i + 1];
  }
  const Vec3 tau_expected = ff + g.kd.cwiseProduct(ref.S);
  EXPECT_LT((adaptive.telemetry().tau_unsat_B_Nm - tau_expected).norm(), 1e-12);
  EXPECT_LT((tau_Nm - Clip(tau_expected, kTorqueLimit_Nm)).norm(), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Hemisphere: q and -q are the same attitude (MODEL.md (8), STYLE.md 7).

TEST(ControllersHemisphere, AntipodalQuaternionsGiveIdenticalTorque) {
  std::mt19937 rng(4242);
  std::normal_distribution<double> n(0.0, 1.0);
  auto random_quat = [&] {
    Quat q(n(rng), n(rng), n(rng), n(rng));
    return q.normalized();
  };
  for (ControllerKind kind : {ControllerKind::kPid, ControllerKind::kAdaptive}) {
    for (int k = 0; k < 200; ++k) {
      RigidBodyState x;
      x.q_NB = random_quat();
      x.w_B_radps = Vec3(n(rng), n(rng), n(rng));
      AttitudeSetpoint sp;
      sp.q_ND = random_quat();
      sp.w_D_radps = 0.3 * Vec3(n(rng), n(rng), n(rng));
      sp.dw_D_radps2 = 0.3 * Vec3(n(rng), n(rng), n(rng));
      RigidBodyState x_flip = x;
      x_flip.q_NB.coeffs() = -x.q_NB.coeffs();
      AttitudeSetpoint sp_flip = sp;
      sp_flip.q_ND.coeffs() = -sp.q_ND.coeffs();
      ControllersConfig cfg;
      cfg.adaptive.theta0 = 0.25 * cfg.adaptive.theta_max;
      Vec3 tau_ref_Nm = Vec3::Zero(), tau_unsat_ref_Nm = Vec3::Zero();
      int variant = 0;
      for (const auto& [xs, sps] : {std::pair{x, sp}, std::pair{x_flip, sp}, std::pair{x, sp_flip},
                                    std::pair{x_flip, sp_flip}}) {
        auto c = make_controller(kind, cfg);
        // Two updates, so that the integrator / Theta-hat path is covered as well.
        c->update(xs, sps, kDt_s);
        const Vec3 tau_Nm = c->update(xs, sps, kDt_s);
        if (variant == 0) {
          tau_ref_Nm = tau_Nm;
          tau_unsat_ref_Nm = c->telemetry().tau_unsat_B_Nm;
        } else {
          EXPECT_LT((tau_Nm - tau_ref_Nm).norm(), 1e-12) << to_string(kind) << " " << variant;
          EXPECT_LT((c->telemetry().tau_unsat_B_Nm - tau_unsat_ref_Nm).norm(), 1e-12);
        }
        ++variant;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Closed loop on the real plant (Table 3 damping on, no contacts), controller at 1 kHz.

struct ClosedLoopResult {
  double final_error_rad = 0.0;
  double max_abs_tau_Nm = 0.0;  // largest |tau_i| over the run
  long saturated_samples = 0;
  double theta_min = 0.0, theta_max_margin = 0.0;  // min Theta-hat_i, min (theta_max_i - Theta_i)
  bool theta_hit_upper = false;
};

ClosedLoopResult RunClosedLoop(ControllerKind kind, const Quat& q_start_NB, const Quat& q_goal_ND,
                               double duration_s) {
  const ControllersConfig cfg;
  const VehicleConfig vehicle;
  const ContactConfig no_contacts;
  auto ctrl = make_controller(kind, cfg);
  RigidBodyState x;
  x.q_NB = q_start_NB;
  AttitudeSetpoint sp;
  sp.q_ND = q_goal_ND;
  ClosedLoopResult r;
  r.theta_min = 1e9;
  r.theta_max_margin = 1e9;
  const long n = std::lround(duration_s / kDt_s);
  for (long k = 0; k < n; ++k) {
    BodyWrench u;
    u.tau_B_Nm = ctrl->update(x, sp, kDt_s);
    r.max_abs_tau_Nm = std::max(r.max_abs_tau_Nm, u.tau_B_Nm.cwiseAbs().maxCoeff());
    if (ctrl->telemetry().saturated) ++r.saturated_samples;
    if (kind == ControllerKind::kAdaptive) {
      const Vec6& th = static_cast<const VehicleFixedAdaptive&>(*ctrl).theta_hat();
      r.theta_min = std::min(r.theta_min, th.minCoeff());
      const Vec6 margin = cfg.adaptive.theta_max - th;
      r.theta_max_margin = std::min(r.theta_max_margin, margin.minCoeff());
      if (margin.minCoeff() == 0.0) r.theta_hit_upper = true;
    }
    x = rk4_step(vehicle, x, u, nullptr, no_contacts, kDt_s);
  }
  r.final_error_rad = geodesic_angle(x.q_NB, q_goal_ND);
  return r;
}

// The eight attitudes of the grid: identity, a 90 deg yaw, (30, 60, 150) deg ZYX, a quaternion
// and its antipode, one 179 deg from identity, one 170 deg from the 90 deg yaw, and a random one.
std::vector<Quat> GridAttitudes() {
  std::vector<Quat> q;
  q.push_back(Quat::Identity());
  q.push_back(Quat(ZyxDeg(0.0, 0.0, 90.0)));
  q.push_back(Quat(ZyxDeg(30.0, 60.0, 150.0)));
  const Quat a(ZyxDeg(-40.0, 25.0, -110.0));
  q.push_back(a);
  q.push_back(Quat(-a.coeffs()));
  q.push_back(Quat(Eigen::AngleAxisd(179.0 * kDegToRad, Vec3(1.0, -2.0, 0.5).normalized())));
  q.push_back(q[1] * Quat(Eigen::AngleAxisd(170.0 * kDegToRad, Vec3(0.3, 1.0, -0.6).normalized())));
  std::mt19937 rng(20240607);
  std::normal_distribution<double> n(0.0, 1.0);
  q.push_back(Quat(n(rng), n(rng), n(rng), n(rng)).normalized());
  return q;
}

TEST(ControllersGrid, GridAttitudesAreWhatTheyClaim) {
  const std::vector<Quat> q = GridAttitudes();
  ASSERT_EQ(q.size(), 8u);
  EXPECT_NEAR(geodesic_angle(q[3], q[4]), 0.0, 1e-15);
  EXPECT_LT(q[3].coeffs().dot(q[4].coeffs()), -0.999);  // antipodal representatives
  EXPECT_NEAR(geodesic_angle(q[0], q[5]) * kRadToDeg, 179.0, 1e-9);
  EXPECT_NEAR(geodesic_angle(q[1], q[6]) * kRadToDeg, 170.0, 1e-9);
}

void RunGrid(ControllerKind kind, double duration_s, double tol_deg) {
  const std::vector<Quat> q = GridAttitudes();
  double worst_deg = 0.0, worst_tau_Nm = 0.0;
  long saturated = 0;
  bool hit_upper = false;
  for (size_t i = 0; i < q.size(); ++i) {
    for (size_t j = 0; j < q.size(); ++j) {
      const ClosedLoopResult r = RunClosedLoop(kind, q[i], q[j], duration_s);
      const double err_deg = r.final_error_rad * kRadToDeg;
      worst_deg = std::max(worst_deg, err_deg);
      worst_tau_Nm = std::max(worst_tau_Nm, r.max_abs_tau_Nm);
      saturated += r.saturated_samples;
      EXPECT_LT(err_deg, tol_deg) << to_string(kind) << " start " << i << " goal " << j;
      // MODEL.md "Actuation": each component clipped to +-50 Nm.
      EXPECT_LE(r.max_abs_tau_Nm, kTorqueLimit_Nm + 1e-12)
          << to_string(kind) << " start " << i << " goal " << j;
      if (kind == ControllerKind::kAdaptive) {
        // (14): the projection keeps Theta-hat inside [0, Theta_max] at every sample.
        EXPECT_GE(r.theta_min, 0.0) << "start " << i << " goal " << j;
        EXPECT_GE(r.theta_max_margin, 0.0) << "start " << i << " goal " << j;
        hit_upper = hit_upper || r.theta_hit_upper;
      }
    }
  }
  ::testing::Test::RecordProperty("worst_final_error_deg", std::to_string(worst_deg));
  ::testing::Test::RecordProperty("worst_abs_tau_Nm", std::to_string(worst_tau_Nm));
  if (kind == ControllerKind::kAdaptive) {
    // K_D S with Lambda g~ ~ 25 rad/s on the large steps asks for hundreds of Nm: the clip and
    // the upper projection bound were both exercised, so the bounds above are not vacuous.
    EXPECT_GT(saturated, 1000);
    EXPECT_GT(worst_tau_Nm, kTorqueLimit_Nm - 1e-9);
    EXPECT_TRUE(hit_upper);
  } else {
    // The PID's attitude term is bounded (|eta_E| = 2 sin(angle) <= 2), and with the paper's
    // gains the torque peaks near 39 Nm on this grid, below the clip. Asserting that makes a
    // gain or inertia-scaling slip (which would push it over) show up here.
    EXPECT_EQ(saturated, 0);
  }
}

TEST(ControllersGrid, PidConvergesFromEveryStartToEveryGoal) {
  // MODEL.md: the PID's slowest closed-loop root is near -k_i / k_p (0.11 /s in yaw), so the
  // error creeps in. Measured worst over the 64 pairs: 2.4 deg at 10 s, 0.65 deg at 20 s,
  // 0.20 deg at 30 s.
  RunGrid(ControllerKind::kPid, 20.0, 1.0);
}

TEST(ControllersGrid, AdaptiveConvergesFromEveryStartToEveryGoal) {
  // Measured worst over the 64 pairs: 2e-4 deg at 2 s, ~1e-12 deg at 10 s (round-off).
  RunGrid(ControllerKind::kAdaptive, 10.0, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Switches, through Simulation / run_config.

Config StepConfig(ControllerKind kind, double duration_s, const ScheduleRow& row) {
  Config cfg;
  cfg.controller = kind;
  cfg.physics.contacts = false;
  cfg.scenario.duration_s = duration_s;
  cfg.scenario.initial.euler_deg = Vec3::Zero();
  cfg.scenario.schedule = {row};
  return cfg;
}

// Geodesic error (deg) of the control samples at the given times.
std::vector<double> ErrorsAtDeg(const Config& cfg, const std::vector<double>& times_s) {
  std::vector<double> out(times_s.size(), -1.0);
  const RunResult r = run_config(cfg, [&](const ControlSample& s) {
    for (size_t k = 0; k < times_s.size(); ++k) {
      if (std::abs(s.t_s - times_s[k]) < 1e-9) out[k] = s.err_rad * kRadToDeg;
    }
  });
  EXPECT_FALSE(r.fault.has_value());
  for (double e : out) EXPECT_GE(e, 0.0) << "a requested time had no control sample";
  return out;
}

TEST(PidErrorFrame, BodyFormConvergesAndPrintedNedFormDoesNot) {
  // MODEL.md (34): stepping from level to (30, 60, 150) deg (140 deg away), the body form
  // converges; the printed NED form is still about 170 deg off 10 s later.
  const ScheduleRow row{0.0, 0.0, 30.0, 60.0, 150.0};
  Config body = StepConfig(ControllerKind::kPid, 20.0, row);
  Config ned = body;
  ned.controllers.pid.error_frame = ErrorFrame::kNed;
  const std::vector<double> body_deg = ErrorsAtDeg(body, {0.0, 10.0, 19.999});
  const std::vector<double> ned_deg = ErrorsAtDeg(ned, {0.0, 10.0, 19.999});
  EXPECT_NEAR(body_deg[0], 140.06, 0.01);
  EXPECT_NEAR(ned_deg[0], 140.06, 0.01);
  // The body form is inside 2 deg at 10 s (measured 1.65 deg; the PID's slow integrator mode,
  // MODEL.md, keeps it above 1 deg) and still closing at 20 s (measured 0.48 deg).
  EXPECT_LT(body_deg[1], 2.0);
  EXPECT_LT(body_deg[2], 0.75);
  EXPECT_LT(body_deg[2], body_deg[1]);
  // The printed form wanders near the antipode (measured 171.9 deg at 10 s, 159 deg at 20 s).
  EXPECT_GT(ned_deg[1], 150.0);
  EXPECT_GT(ned_deg[2], 90.0);
}

TEST(AdaptiveRegressor, DesiredRegressorFreezesThetaOnAStepSchedule) {
  // (39) as printed: on raw steps w_d = dw_d = 0, so Phi = 0 and (14) never moves Theta-hat.
  for (Regressor reg : {Regressor::kDesired, Regressor::kReference}) {
    Config cfg;
    cfg.controller = ControllerKind::kAdaptive;
    cfg.physics.contacts = false;
    cfg.scenario.duration_s = 20.0;  // first four Table 4 rows
    cfg.controllers.adaptive.regressor = reg;
    cfg.controllers.adaptive.theta0 = (Vec6() << 0.1, 0.2, 0.3, 0.2, 0.1, 0.3).finished();
    const Vec6 theta0 = cfg.controllers.adaptive.theta0;
    const Vec6 theta_max = cfg.controllers.adaptive.theta_max;
    Simulation sim(cfg);
    double max_change = 0.0, min_theta = 1e9, min_margin = 1e9, last_err_deg = 0.0;
    while (!sim.done()) {
      if (const ControlSample* s = sim.step()) {
        const Vec6& th = sim.controller().telemetry().theta_hat;
        max_change = std::max(max_change, (th - theta0).cwiseAbs().maxCoeff());
        min_theta = std::min(min_theta, th.minCoeff());
        min_margin = std::min(min_margin, (theta_max - th).minCoeff());
        last_err_deg = s->err_rad * kRadToDeg;
      }
    }
    ASSERT_FALSE(sim.fault().has_value());
    EXPECT_GE(min_theta, 0.0);
    EXPECT_GE(min_margin, 0.0);
    if (reg == Regressor::kDesired) {
      EXPECT_EQ(max_change, 0.0);
    } else {
      // The reference-rate regressor (default) does adapt on the same schedule.
      EXPECT_GT(max_change, 0.05);
    }
    // Either way the loop (a PD on S at least) holds the last Table 4 setpoint.
    EXPECT_LT(last_err_deg, 1.0);
  }
}

TEST(AdaptiveProjection, ThetaStaysInsideTheBoxOverTheFullTable4Run) {
  // MODEL.md (14): the projection onto [0, Theta_max] is part of the controller.
  Config cfg;
  cfg.controller = ControllerKind::kAdaptive;
  cfg.physics.contacts = false;
  Simulation sim(cfg);
  const Vec6 theta_max = cfg.controllers.adaptive.theta_max;
  double min_theta = 1e9, min_margin = 1e9;
  Vec6 theta_last = Vec6::Zero();
  while (!sim.done()) {
    if (sim.step()) {
      const Vec6& th = sim.controller().telemetry().theta_hat;
      min_theta = std::min(min_theta, th.minCoeff());
      min_margin = std::min(min_margin, (theta_max - th).minCoeff());
      theta_last = th;
    }
  }
  ASSERT_FALSE(sim.fault().has_value());
  EXPECT_GE(min_theta, 0.0);
  EXPECT_GE(min_margin, 0.0);
  // Both faces of the box are reached on this run (the damping estimates wind up to Theta_max
  // during saturated steps), so the projection was active and the bounds above could fail.
  EXPECT_EQ(min_theta, 0.0);
  EXPECT_EQ(min_margin, 0.0);
  EXPECT_TRUE(theta_last.allFinite());
}

}  // namespace
}  // namespace auvtune::engine
