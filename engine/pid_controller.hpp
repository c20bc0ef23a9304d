// Intrinsic nonlinear PID on SO(3), MODEL.md (33)-(37).
#pragma once

#include "controller.hpp"

namespace auvtune::engine {

class IntrinsicPid final : public AttitudeController {
 public:
  IntrinsicPid(const PidGains& gains, double torque_limit_Nm);

  ControllerKind kind() const override { return ControllerKind::kPid; }
  void reset() override;
  Vec3 update(const RigidBodyState& x, const AttitudeSetpoint& sp, double dt_s) override;
  const ControllerTelemetry& telemetry() const override { return telemetry_; }
  Eigen::VectorXd internal_state() const override { return omega_i_B_; }
  void set_internal_state(const Eigen::VectorXd& s) override;

  const PidGains& gains() const { return gains_; }
  // Keeps the integrator: a gain change mid-run must not kick the vehicle.
  void set_gains(const PidGains& gains) {
    gains_ = gains;
    if (!gains_.restoring_feedforward) telemetry_.tau_restoring_B_Nm.setZero();
  }

 private:
  PidGains gains_;
  double torque_limit_Nm_;
  Vec3 omega_i_B_ = Vec3::Zero();  // intrinsic integrator state Omega_i, (36)
  ControllerTelemetry telemetry_;
};

}  // namespace auvtune::engine
