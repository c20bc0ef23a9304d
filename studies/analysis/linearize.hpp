// The Jacobian of the engine's own sampled closed-loop map (issue 14): one control period of
// Simulation::step from a LoopState, differentiated by central differences. Nothing here models
// the vehicle a second time: every evaluation is the engine's step, with its RK4 substeps, the
// zero-order hold, the controller's update with its states, the thrusters' lag and the sensors'
// delay line.
#pragma once

#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "loop_coordinates.hpp"

namespace auvtune::studies::analysis {

// One control period from a state near the operating point. The simulation is owned by the
// caller and is left at the end of the last period evaluated.
class LoopMap {
 public:
  LoopMap(Simulation& sim, const LoopCoordinates& coords);
  // z_k+1 for z_k and the torque d added to the command at the actuators; *y_B_Nm (if given) is
  // the controller's command at the sample, before d. Throws std::runtime_error on a fault.
  Eigen::VectorXd advance(const Eigen::VectorXd& z, const Vec3& d_B_Nm, Vec3* y_B_Nm = nullptr) const;
  const LoopCoordinates& coordinates() const { return coords_; }
  int physics_steps() const { return ratio_; }

 private:
  Simulation& sim_;
  const LoopCoordinates& coords_;
  int ratio_;
};

// z_k+1 = A z_k + B d_k, y_k = C z_k about the operating point, where the loop is closed by the
// controller (u = y + d at the actuators). Breaking the loop at the actuators gives the open
// loop A - B C from u to y.
struct LinearLoop {
  double T_c_s = 0.0;
  Eigen::MatrixXd A;  // n x n, closed loop
  Eigen::MatrixXd B;  // n x 3, per N m of d
  Eigen::MatrixXd C;  // 3 x n, N m of command per unit of z
  Eigen::VectorXd drift;  // F(0): where the operating point itself goes in one period
  Vec3 command_B_Nm = Vec3::Zero();  // y at the operating point
  std::vector<StateLabel> labels;
};

LinearLoop linearize(const LoopMap& map, double T_c_s);

// An eigenvalue z of A with its continuous equivalent s = ln(z) / T_c.
struct Pole {
  std::complex<double> z;
  std::optional<std::complex<double>> s;  // none at z = 0 (a state the next sample forgets)
  double wn_radps = 0.0;   // |s|
  double zeta = 1.0;       // -Re(s) / |s|
  std::optional<double> tau_s;  // -1 / Re(s) for Re(s) < 0
  bool pair = false;       // one of a complex pair (only the upper one is listed)
  std::string dominant;    // the coordinate with the largest participation factor
  std::string group;       // the group (roll, pitch, ..., thrusters) with the largest sum
  double participation = 0.0;  // the dominant coordinate's share, in [0, 1]
};

// The poles of the closed loop, slowest first (by |s|; z = 0 last), each labelled by
// participation factors |v_k w_k| (right and left eigenvectors), which do not depend on the
// units of the coordinates.
std::vector<Pole> closed_loop_poles(const LinearLoop& l);

}  // namespace auvtune::studies::analysis
