#include "pid_controller.hpp"

#include <stdexcept>

namespace auvtune::engine {

IntrinsicPid::IntrinsicPid(const PidGains& gains, double torque_limit_Nm)
    : gains_(gains), torque_limit_Nm_(torque_limit_Nm) {}

void IntrinsicPid::reset() {
  omega_i_B_.setZero();
  telemetry_ = {};
}

void IntrinsicPid::set_internal_state(const Eigen::VectorXd& s) {
  if (s.size() != 3) throw std::invalid_argument("the PID's internal state is Omega_i, 3 values");
  omega_i_B_ = s;
}

Vec3 IntrinsicPid::update(const RigidBodyState& x, const AttitudeSetpoint& sp, double dt_s) {
  // (33) E = R_d^T R is the rotation of q_e = q_d^* (x) q. With R(q) = (w^2 - v.v) I + 2 v v^T
  // + 2 w [v]x, the body-frame gradient (34) vee(E - E^T) is 4 w_e v_e: no matrices needed,
  // and it is the same for q_e and -q_e.
  const Quat q_e = sp.q_ND.conjugate() * x.q_NB;
  Vec3 eta_E = 4.0 * q_e.w() * q_e.vec();
  if (gains_.error_frame == ErrorFrame::kNed) {
    // The printed R R_d^T - R_d R^T is the same error seen from NED, R (E - E^T) R^T; fed to
    // body torques it is wrong unless R_d = I (MODEL.md).
    eta_E = x.q_NB * eta_E;
  }
  const Vec3& w = x.w_B_radps;
  // (35), E^T w_d. A step schedule has w_d = +0, whose rotation is +0 exactly (v + w uv + u x uv
  // with every term a signed zero, the first +0), and w - (+0) is w to the bit: skip it then.
  const Vec3 omega_e =
      sp.w_D_radps.isZero(0.0) ? w : Vec3(w - q_e.conjugate() * sp.w_D_radps);

  const Vec3& I_hat = gains_.inertia_estimate_kgm2;
  const Vec3 T_u = -gains_.kp.cwiseProduct(eta_E) - gains_.kd.cwiseProduct(omega_e) -
                   gains_.ki.cwiseProduct(omega_i_B_);  // (37)
  Vec3 tau_unsat = I_hat.cwiseProduct(T_u);             // tau_2 = I-hat T^u
  // Restoring feed-forward: minus the moment r_B-hat x f_B-hat of PLANT.md 1, from the
  // controller's own estimates (f_B-hat = R^T [0, 0, -B-hat]).
  if (gains_.restoring_feedforward) {
    const Vec3 f_B_hat = -gains_.buoyancy_estimate_N * (x.q_NB.conjugate() * Vec3::UnitZ());
    telemetry_.tau_restoring_B_Nm = -gains_.r_B_estimate_m.cross(f_B_hat);
    tau_unsat += telemetry_.tau_restoring_B_Nm;
  }
  const Vec3 tau = saturate(tau_unsat, torque_limit_Nm_);

  telemetry_.attitude_error_B = eta_E;
  telemetry_.rate_error_B = omega_e;
  telemetry_.integrator_B = omega_i_B_;
  telemetry_.tau_unsat_B_Nm = tau_unsat;
  telemetry_.saturated = tau != tau_unsat;

  // (36), forward Euler at the control period.
  const Vec3 cross_term =
      (I_hat.cwiseProduct(omega_i_B_).cross(w) + I_hat.cwiseProduct(w).cross(omega_i_B_))
          .cwiseQuotient(I_hat);
  const Vec3 d_omega_i = -0.5 * (w.cross(omega_i_B_) - cross_term) + eta_E;
  omega_i_B_ += dt_s * d_omega_i;
  return tau;
}

}  // namespace auvtune::engine
