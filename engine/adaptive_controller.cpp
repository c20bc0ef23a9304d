#include "adaptive_controller.hpp"

#include <algorithm>
#include <stdexcept>

namespace auvtune::engine {

VehicleFixedAdaptive::VehicleFixedAdaptive(const AdaptiveGains& gains, double torque_limit_Nm)
    : gains_(gains),
      torque_limit_Nm_(torque_limit_Nm),
      theta_hat_(gains.theta0),
      restoring_hat_Nm_(gains.restoring_theta0) {}

void VehicleFixedAdaptive::reset() {
  theta_hat_ = gains_.theta0;
  restoring_hat_Nm_ = gains_.restoring_theta0;
  telemetry_ = {};
  telemetry_.theta_hat = theta_hat_;
  telemetry_.restoring_hat_Nm = restoring_hat_Nm_;
}

void VehicleFixedAdaptive::set_gains(const AdaptiveGains& gains) {
  gains_ = gains;
  theta_hat_ = theta_hat_.cwiseMax(0.0).cwiseMin(gains_.theta_max);
  restoring_hat_Nm_ = std::clamp(restoring_hat_Nm_, 0.0, gains_.restoring_theta_max);
}

Eigen::VectorXd VehicleFixedAdaptive::internal_state() const {
  Eigen::VectorXd s(7);
  s << theta_hat_, restoring_hat_Nm_;
  return s;
}

void VehicleFixedAdaptive::set_internal_state(const Eigen::VectorXd& s) {
  if (s.size() != 7)
    throw std::invalid_argument("the adaptive law's internal state is Theta-hat and z_b B-hat, 7 values");
  theta_hat_ = s.head<6>();
  restoring_hat_Nm_ = s[6];
}

Vec3 VehicleFixedAdaptive::update(const RigidBodyState& x, const AttitudeSetpoint& sp,
                                  double dt_s) {
  const Vec3& w = x.w_B_radps;
  // (8): q-tilde = q* (x) q_d, in the w >= 0 hemisphere so that q and -q act alike.
  const Quat q_err = quat_error_shortest(x.q_NB, sp.q_ND);
  const Vec3 g = q_err.vec();
  // E^T = R^T R_d = R(q-tilde): maps the desired frame into the body frame.
  const Mat3 Et = q_err.toRotationMatrix();
  const Vec3 w_d_B = Et * sp.w_D_radps;
  const Vec3 w_tilde = w_d_B - w;                   // (9)
  const Vec3 Lg = gains_.lambda.cwiseProduct(g);
  const Vec3 S = w_tilde + Lg;                      // (10)
  const Vec3 dg = 0.5 * (q_err.w() * w_tilde - g.cross(w_tilde));
  // d/dt (E^T w_d) = E^T dw_d - w x (E^T w_d), all in body axes.
  const Vec3 dw_d_B = Et * sp.dw_D_radps2 - w.cross(w_d_B);

  // (39): the regressor rows use the reference rate w_r = E^T w_d + Lambda g (Slotine-Li) by
  // default; `desired` keeps the printed p_d, q_d, r_d, which vanish on a step schedule.
  Vec3 rate, accel;
  if (gains_.regressor == Regressor::kReference) {
    rate = w_d_B + Lg;
    accel = dw_d_B + gains_.lambda.cwiseProduct(dg);
  } else {
    rate = w_d_B;
    accel = dw_d_B;
  }
  Eigen::Matrix<double, 3, 6> Phi = Eigen::Matrix<double, 3, 6>::Zero();
  for (int i = 0; i < 3; ++i) {
    Phi(i, 2 * i) = accel[i];
    Phi(i, 2 * i + 1) = std::abs(rate[i]) * rate[i];
  }

  Vec3 tau_unsat = Phi * theta_hat_ + gains_.kd.cwiseProduct(S);  // (12)
  // The restoring column of Phi, -(e_3 x R^T e_3): with Theta's z_b B it is minus the pendulum
  // moment r_B x f_B of PLANT.md 1 for r_B = (0, 0, -z_b), so the term cancels it once learnt.
  Vec3 phi_restoring = Vec3::Zero();
  if (gains_.restoring_term) {
    const Vec3 down_B = x.q_NB.conjugate() * Vec3::UnitZ();
    phi_restoring = -Vec3::UnitZ().cross(down_B);
    tau_unsat += phi_restoring * restoring_hat_Nm_;
  }
  const Vec3 tau = saturate(tau_unsat, torque_limit_Nm_);

  telemetry_.attitude_error_B = g;
  telemetry_.rate_error_B = S;
  telemetry_.integrator_B.setZero();
  telemetry_.theta_hat = theta_hat_;
  telemetry_.restoring_hat_Nm = restoring_hat_Nm_;
  telemetry_.tau_restoring_B_Nm = phi_restoring * restoring_hat_Nm_;
  telemetry_.tau_unsat_B_Nm = tau_unsat;
  telemetry_.saturated = tau != tau_unsat;

  // (14) by forward Euler, then the projection onto [0, Theta_max]: without the upper bound
  // Theta-hat winds up while the torque saturates (MODEL.md).
  theta_hat_ += dt_s * gains_.gamma.cwiseProduct(Phi.transpose() * S);
  theta_hat_ = theta_hat_.cwiseMax(0.0).cwiseMin(gains_.theta_max);
  if (gains_.restoring_term) {
    restoring_hat_Nm_ += dt_s * gains_.restoring_gamma * phi_restoring.dot(S);
    restoring_hat_Nm_ = std::clamp(restoring_hat_Nm_, 0.0, gains_.restoring_theta_max);
  }
  return tau;
}

}  // namespace auvtune::engine
