// Vehicle-fixed-frame adaptive controller, MODEL.md (8)-(14) with the regressor (39).
#pragma once

#include "controller.hpp"

namespace auvtune::engine {

class VehicleFixedAdaptive final : public AttitudeController {
 public:
  VehicleFixedAdaptive(const AdaptiveGains& gains, double torque_limit_Nm);

  ControllerKind kind() const override { return ControllerKind::kAdaptive; }
  void reset() override;
  Vec3 update(const RigidBodyState& x, const AttitudeSetpoint& sp, double dt_s) override;
  const ControllerTelemetry& telemetry() const override { return telemetry_; }
  // (Theta-hat, z_b B-hat): 7 values, set unclipped.
  Eigen::VectorXd internal_state() const override;
  void set_internal_state(const Eigen::VectorXd& s) override;

  const AdaptiveGains& gains() const { return gains_; }
  // Keeps Theta-hat (clipped into the new projection box).
  void set_gains(const AdaptiveGains& gains);
  const Vec6& theta_hat() const { return theta_hat_; }

 private:
  AdaptiveGains gains_;
  double torque_limit_Nm_;
  Vec6 theta_hat_;  // (I_xx, a_p, I_yy, a_q, I_zz, a_r)
  double restoring_hat_Nm_ = 0.0;  // z_b B estimate of the restoring term
  ControllerTelemetry telemetry_;
};

}  // namespace auvtune::engine
