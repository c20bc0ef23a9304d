// Rigid-body 6-DOF dynamics of MODEL.md ((4), (5) with the centre of mass at the body origin),
// Table 3's disturbance torque, translational drag, and an RK4 step on the quaternion.
#pragma once

#include <array>

#include "config.hpp"

namespace auvtune::engine {

struct RigidBodyState {
  Vec3 p_N_m = Vec3::Zero();      // centre of mass in NED
  Vec3 v_B_mps = Vec3::Zero();    // linear velocity, body frame
  Quat q_NB = Quat::Identity();   // attitude, body to NED (v_N = R_NB v_B)
  Vec3 w_B_radps = Vec3::Zero();  // angular velocity, body frame
};

// Force and torque on the vehicle about its centre of mass, body frame.
struct BodyWrench {
  Vec3 f_B_N = Vec3::Zero();
  Vec3 tau_B_Nm = Vec3::Zero();
};

// One contact point found by collision detection at the start of a physics step. Between
// detections the penetration is updated from the body's motion (linearised about the detected
// geometry), so the contact spring is integrated by RK4 like every other force.
struct ContactPoint {
  Vec3 r_B_m;      // point on the vehicle, body frame
  Vec3 n_N;        // unit wall normal pointing into the tank (away from the wall), NED
  Vec3 p0_N_m;     // where the vehicle point was at detection, NED
  double depth0_m; // penetration at detection (> 0 inside the wall, < 0 a gap)
};

struct ContactSet {
  static constexpr int kMaxPoints = 24;  // 6 walls x 4 manifold points
  std::array<ContactPoint, kMaxPoints> points;
  int count = 0;
};

// Table 3, odd-symmetric reading: dtau2_i = -(a_i |w_i| w_i + b_i w_i).
Vec3 disturbance_torque_B(const VehicleConfig& v, const Vec3& w_B_radps);
// Delta tau_1 = -(D_l v + D_q |v| v), body frame.
Vec3 drag_force_B(const VehicleConfig& v, const Vec3& v_B_mps);
// Surge force that holds u_d: the drag at u_d plus k_u (u_d - u); Y = Z = 0 (MODEL.md).
Vec3 surge_force_B(const VehicleConfig& v, double u_desired_mps, double u_mps);

// Spring-damper normal force with regularised Coulomb friction, summed over the points.
BodyWrench contact_wrench_B(const ContactSet& contacts, const ContactConfig& params,
                            const RigidBodyState& x);

// What the plant of PLANT.md adds over one physics step: hydrostatics and added mass from the
// config, the current and the held part of the disturbance torque at the step's start t_k.
struct PlantStep {
  const PlantConfig* plant = nullptr;     // null: MODEL.md's plant, unchanged
  double weight_N = 0.0;                  // W = M g
  Vec3 v_c_N_mps = Vec3::Zero();          // water current, NED, held over the step (PLANT.md 3)
  Vec3 tau_held_B_Nm = Vec3::Zero();      // bias + pulses + random at t_k (PLANT.md 4)
  double t0_s = 0.0;                      // t_k, for the wave evaluated at each stage
  // The wave at t_k, t_k + h/2, t_k + h when the caller has it (WaveStages); otherwise the step
  // sums the waves of the config at those times itself.
  bool wave_given = false;
  Vec3 tau_wave_B_Nm[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
};

// The step's constant part for a plant config (null when no physical part is on).
PlantStep make_plant_step(const VehicleConfig& vehicle, const PlantConfig* plant);

// One RK4 step of length dt with the actuator wrench held (zero-order hold). The disturbance,
// drag and contact forces are re-evaluated at each stage. `contacts` may be null. With `plant`
// (PLANT.md 1-4 on), drag acts on the velocity relative to the water, hydrostatics and the wave
// are evaluated at each stage, and added mass enters both equations of motion.
RigidBodyState rk4_step(const VehicleConfig& vehicle, const RigidBodyState& x,
                        const BodyWrench& actuator, const ContactSet* contacts,
                        const ContactConfig& contact_params, double dt_s);
// The same with the plant's terms (plant.plant must be set). A separate function so that
// MODEL.md's step above stays exactly what it was.
RigidBodyState rk4_step(const VehicleConfig& vehicle, const RigidBodyState& x,
                        const BodyWrench& actuator, const ContactSet* contacts,
                        const ContactConfig& contact_params, double dt_s, const PlantStep& plant);

double kinetic_energy_J(const VehicleConfig& vehicle, const RigidBodyState& x);

}  // namespace auvtune::engine
