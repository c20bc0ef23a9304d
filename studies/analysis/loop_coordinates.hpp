// The coordinates of linear analysis (issue 14): a vector z that names a run's LoopState near an
// operating point, z = 0 at the point. Local where the state lives on a manifold: the attitude
// is a rotation vector in body axes, q = q_op (x) exp(delta), so every coordinate is a plain
// number with a unit and the Jacobian is square. Position is left out (nothing in the step
// depends on it away from the walls, and contacts are off in analysis).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "simulation.hpp"
#include "studies/engine_types.hpp"

namespace auvtune::studies::analysis {

using LoopState = Simulation::LoopState;

enum class StateKind { kVelocity, kAngle, kRate, kIntegrator, kEstimate, kThrust };

struct StateLabel {
  std::string name;   // "pitch rate", "Theta-hat I_yy", "thruster 3", "delayed 2: roll angle"
  std::string group;  // what the coordinate belongs to: roll, pitch, yaw, surge, sway, heave,
                      // thrusters (pole labels sum participations over a group)
  StateKind kind = StateKind::kAngle;
  std::string unit;
  int delay = 0;      // 0: the present state; k: the k-th oldest measurement in the delay line
};

class LoopCoordinates {
 public:
  // controller_states: which entries of LoopState::controller are coordinates; the others stay
  // at the operating point's value (a frozen Theta-hat, a restoring estimate that is switched off).
  LoopCoordinates(const LoopState& op, ControllerKind kind, const std::vector<bool>& controller_states);

  int size() const { return static_cast<int>(labels_.size()); }
  const std::vector<StateLabel>& labels() const { return labels_; }
  const LoopState& op() const { return op_; }

  // The state at z (the operating point plus z), and the coordinates of a state.
  LoopState at(const Eigen::VectorXd& z) const;
  Eigen::VectorXd of(const LoopState& s) const;
  // The central-difference step of each coordinate, in its unit.
  Eigen::VectorXd steps() const;

 private:
  LoopState op_;
  std::vector<int> controller_index_;  // LoopState::controller entries that are coordinates
  std::vector<StateLabel> labels_;
};

// The controller entries that are coordinates: the PID's Omega_i always; the adaptive law's
// Theta-hat when it is live (not frozen), its restoring estimate when the term is on as well.
std::vector<bool> controller_coordinates(ControllerKind kind, bool estimates_live, bool restoring_term);

}  // namespace auvtune::studies::analysis
