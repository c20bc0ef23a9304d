// One simulation run: a const model (the resolved Config) and the mutable state that the step
// advances (STYLE.md 2, after MuJoCo's mjModel/mjData). The step never reads the clock; pacing
// belongs to whoever calls it (STYLE.md 3).
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <string>

#include "controller.hpp"
#include "plant.hpp"
#include "setpoint_schedule.hpp"
#include "tank_contacts.hpp"

namespace auvtune::engine {

// The plant's side of a control sample (PLANT.md): what the parts that are on did.
struct PlantTelemetry {
  RigidBodyState measured;              // what the controller saw (sensors on: noisy, delayed)
  Vec3 tau_demanded_B_Nm = Vec3::Zero();  // the torque asked of the actuators
  Vec3 tau_achieved_B_Nm = Vec3::Zero();  // the torque they produce (box: clipped; thrusters: B F)
  Vec3 f_achieved_B_N = Vec3::Zero();
  std::array<double, kMaxThrusters> thrust_N{};  // F_k per thruster
  unsigned at_limit_mask = 0;           // bit i: thruster i's allocation was clipped
  Vec3 tau_disturbance_B_Nm = Vec3::Zero();  // PLANT.md 4 at the sample time
  Vec3 v_current_N_mps = Vec3::Zero();
};

// What the run looked like at one control sample (the row of the CSV).
struct ControlSample {
  long step = 0;                    // physics step index; t = step * dt
  double t_s = 0.0;
  RigidBodyState x;
  Vec3 tau_B_Nm = Vec3::Zero();     // saturated torque, held until the next sample
  Vec3 f_B_N = Vec3::Zero();        // surge force, held likewise
  SetpointSample setpoint;
  Vec3 euler_rad = Vec3::Zero();    // actual (roll, pitch, yaw)
  Vec3 euler_d_rad = Vec3::Zero();  // desired (roll, pitch, yaw) of R_d(t)
  double err_rad = 0.0;             // geodesic angle between R and R_d(t)
  bool contact = false;             // some point penetrates a wall at this sample
  bool saturated = false;
  PlantTelemetry plant;
};

class Simulation {
 public:
  explicit Simulation(const Config& cfg);
  // Not movable: the plant step points into the simulation's own config.
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const Config& config() const { return cfg_; }
  const SetpointSchedule& schedule() const { return schedule_; }
  AttitudeController& controller() { return *controller_; }
  const RigidBodyState& state() const { return x_; }

  // Advances one physics step of dt. At a control step it first samples the controller and
  // returns the sample; otherwise returns nullptr. Does nothing once done() or faulted.
  const ControlSample* step();

  long steps_done() const { return step_; }
  long steps_total() const { return steps_total_; }
  double time_s() const { return step_ * cfg_.physics.dt_s; }
  bool done() const { return step_ >= steps_total_ || fault_.has_value(); }
  const std::optional<std::string>& fault() const { return fault_; }
  double max_penetration_m() const { return max_penetration_m_; }
  long contact_steps() const { return contact_steps_; }
  const TankContacts* contacts() const { return tank_.get(); }
  // The contact points found for the last step (pictures mark them; depth0_m > 0 touches).
  const ContactSet& contact_set() const { return contact_set_; }

  // Replaces the controller; the new one starts from reset (integrator 0, Theta-hat(0)).
  void switch_controller(ControllerKind kind);
  // New gains for one controller. The running controller keeps its states (a gain change must
  // not kick the vehicle); the config records them for the next switch or reset.
  void set_pid_gains(const PidGains& g);
  void set_adaptive_gains(const AdaptiveGains& g);
  // Replaces the schedule from now on: row times count from the current time, and the first
  // move starts from the current desired attitude. Metrics recorders must be recreated.
  void replace_schedule(std::vector<ScheduleRow> rows, SmoothingConfig smoothing);
  // Replaces the plant from the next step (PLANT.md parts switched or changed live). The new
  // parts start fresh: thrust 0, sensor FIFO filled with the present state, processes at 0.
  void set_plant(const PlantConfig& p);
  const ThrusterBank* thrusters() const { return thrusters_.get(); }
  // A live run has no end: done() only on a fault.
  void set_unbounded() { steps_total_ = std::numeric_limits<long>::max(); }

  // What a run carries from one control sample to the next: linear analysis (studies/analysis)
  // reads it at an operating point and perturbs it, so that it linearises this very step. The
  // random processes (current, disturbance, noise draws) are not part of it.
  struct LoopState {
    long step = 0;                            // physics steps done (the time)
    RigidBodyState x;
    Eigen::VectorXd controller;               // AttitudeController::internal_state()
    ThrustVector thrust_N;                    // F_k-1 of the thrusters; empty with the box
    std::vector<RigidBodyState> delay_line;   // the sensors' waiting measurements, oldest first
    Vec3 gyro_bias_B_radps = Vec3::Zero();
  };
  LoopState loop_state() const;
  // Sets it (sizes as loop_state() gives them, std::invalid_argument otherwise) and clears a
  // fault: the next step() starts from it.
  void set_loop_state(const LoopState& s);
  // A torque added to the command of every control sample before the actuators, body frame: the
  // test input of a frequency response measured by injection (zero: none).
  void set_torque_injection_B_Nm(const Vec3& d_B_Nm);
  // The controller's torque command at the last control sample, before the injection: what the
  // actuators are asked for (with thrusters the demand before any clipping, PLANT.md 6).
  Vec3 torque_command_B_Nm() const;

 private:
  Config cfg_;
  SetpointSchedule schedule_;
  std::unique_ptr<AttitudeController> controller_;
  std::unique_ptr<TankContacts> tank_;
  RigidBodyState x_;
  ContactSet contact_set_;
  BodyWrench actuator_;
  ControlSample sample_;
  Vec3 injection_B_Nm_ = Vec3::Zero();
  bool injecting_ = false;
  // PLANT.md's parts, built by build_plant from cfg_.plant; each null or off when switched off.
  void build_plant(const RigidBodyState& x_seen_before);
  PlantStep plant_step_;
  bool plant_telemetry_ = false;  // some part beyond MODEL.md's plant is on
  GaussMarkov3 current_;
  DisturbanceModel disturbance_;
  WaveStages wave_stages_;
  std::unique_ptr<SensorModel> sensors_;
  std::unique_ptr<ThrusterBank> thrusters_;
  int control_ratio_ = 1;
  long step_ = 0;
  long steps_total_ = 0;
  double max_penetration_m_ = 0.0;
  long contact_steps_ = 0;
  std::optional<std::string> fault_;
};

// Initial state of a scenario (Euler angles converted at this edge).
RigidBodyState initial_state(const ScenarioConfig& s);

}  // namespace auvtune::engine
