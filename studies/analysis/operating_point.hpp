// Where the loop is linearised (issue 14): the state of a scenario at a time T, or a trim at a
// given attitude and surge speed, solved as a fixed point of the engine's own step.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "linearize.hpp"

namespace auvtune::studies::analysis {

struct OperatingPointSpec {
  std::optional<double> at_s;          // the scenario's state at this time (a control sample)
  std::optional<Vec3> attitude_deg;    // else a trim at this (roll, pitch, yaw) ...
  double speed_mps = 0.0;              // ... and surge speed; neither: level trim at rest
  bool estimates_live = true;          // the adaptive law's Theta-hat as states, or frozen
  // A state given whole (a live simulation's, the server's GET /api/analysis), with
  // attitude_deg and speed_mps the setpoint it holds; it must come from a Simulation of the same
  // plant. When its controller is another kind, the analysed one starts from reset there.
  std::optional<LoopState> state;
};

struct OperatingPoint {
  std::string kind;       // "trim", "run" or "given"
  double t_s = 0.0;       // the run's time (0 for a trim)
  LoopState state;
  Vec3 setpoint_deg = Vec3::Zero();  // the desired (roll, pitch, yaw) the controller holds
  Vec3 attitude_deg = Vec3::Zero();  // the vehicle's
  double speed_mps = 0.0;            // the desired surge speed
  // max |F(z) - z| over one period in the coordinates: 0 at an equilibrium.
  double residual = 0.0;
  bool equilibrium = false;
  std::vector<std::string> notes;    // what was changed or could not be met, for the reader
};

// The configuration the analysis steps: the user's, with what is not a state of the loop taken
// out and said so in `notes`: contacts off (away from the walls), every random process and noise
// at zero, the waves left out (a time-varying input), a frozen Theta-hat as zero adaptation
// gains; a trim gets a one-row schedule that holds the attitude and speed.
Config analysis_config(const Config& user, const OperatingPointSpec& spec, std::vector<std::string>& notes);

// Builds the operating point on `sim`, which must be built from analysis_config(user, spec).
// A run (at_s) steps `user` itself (noise and all) to T and takes its LoopState; a trim solves
// F(z) = z by Gauss-Newton over every coordinate but the attitude (and a frozen Theta-hat), and
// when the controller cannot hold that attitude (no integral action against a restoring moment)
// frees the attitude too and says where the equilibrium is. Throws engine::ConfigError naming
// --at or --attitude-deg for an operating point that does not exist.
OperatingPoint operating_point(const Config& user, const OperatingPointSpec& spec, Simulation& sim,
                               std::vector<std::string> notes);

// The coordinates used at an operating point (which controller states are in z).
LoopCoordinates coordinates_at(const OperatingPoint& op, const Config& cfg, bool estimates_live);

}  // namespace auvtune::studies::analysis
