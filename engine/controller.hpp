// The attitude-controller interface (STYLE.md 1, after PX4's AttitudeControl): pure classes
// with no I/O. The caller holds the returned torque over the control period.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "dynamics.hpp"

namespace auvtune::engine {

// The desired frame {d}: attitude, and its angular velocity and acceleration expressed in {d}.
struct AttitudeSetpoint {
  Quat q_ND = Quat::Identity();
  Vec3 w_D_radps = Vec3::Zero();
  Vec3 dw_D_radps2 = Vec3::Zero();
};

struct ControllerTelemetry {
  Vec3 attitude_error_B = Vec3::Zero();  // eta_E (34) for the PID, g-tilde (8) for the adaptive
  Vec3 rate_error_B = Vec3::Zero();      // Omega_e (35) for the PID, S (10) for the adaptive
  Vec3 integrator_B = Vec3::Zero();      // Omega_i (36); zero for the adaptive controller
  Vec6 theta_hat = Vec6::Zero();         // Theta-hat (14); zero for the PID
  double restoring_hat_Nm = 0.0;         // the restoring coefficient z_b B estimate (adaptive)
  Vec3 tau_restoring_B_Nm = Vec3::Zero();  // the restoring term or feed-forward in the torque
  Vec3 tau_unsat_B_Nm = Vec3::Zero();    // torque before saturation
  bool saturated = false;                // some axis was clipped this sample
};

class AttitudeController {
 public:
  virtual ~AttitudeController() = default;
  virtual ControllerKind kind() const = 0;
  // Clears the internal states (integrator, Theta-hat back to Theta-hat(0)).
  virtual void reset() = 0;
  // Torque for this sample, saturated; internal states advance by forward Euler over dt_s.
  virtual Vec3 update(const RigidBodyState& x, const AttitudeSetpoint& sp, double dt_s) = 0;
  virtual const ControllerTelemetry& telemetry() const = 0;
  // The states carried from one sample to the next (the PID's Omega_i; the adaptive law's
  // Theta-hat, then its restoring estimate), as one vector: linear analysis perturbs them.
  virtual Eigen::VectorXd internal_state() const = 0;
  // Sets them from a vector of internal_state()'s size (std::invalid_argument otherwise).
  virtual void set_internal_state(const Eigen::VectorXd& s) = 0;
};

// Element-wise clip to +-limit (the thruster limit, MODEL.md "Actuation").
// Inline: every control sample calls it.
inline Vec3 saturate(const Vec3& tau_Nm, double limit_Nm) {
  return tau_Nm.cwiseMax(-limit_Nm).cwiseMin(limit_Nm);
}

std::unique_ptr<AttitudeController> make_controller(ControllerKind kind,
                                                    const ControllersConfig& cfg);

}  // namespace auvtune::engine
