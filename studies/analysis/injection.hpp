// The frequency response measured on the nonlinear engine, as a check of the linearisation
// (issue 14; MATLAB's frestimate idea): a small sine added to one axis's torque command at the
// actuators, from the operating point, and the loop transfer estimated by correlation over whole
// periods, L = -Y / U with u = y + d. A run without the sine is subtracted first, so that an
// operating point that moves (mid-step) leaves less of its own motion in the estimate.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "linearize.hpp"

namespace auvtune::studies::analysis {

struct InjectionSpec {
  int axis = 0;
  double frequency_hz = 1.0;  // adjusted so that the measurement spans whole periods of samples
  double amplitude_Nm = 0.2;
  double settle_s = 5.0;      // the sine runs this long before the measurement starts
  int periods = 4;            // measured periods (at least min_measure_s)
  double min_measure_s = 2.0;
};

struct InjectionResult {
  int axis = 0;
  double frequency_hz = 0.0;  // as measured (whole periods)
  std::complex<double> L;
  bool saturated = false;     // some sample clipped (controller, box or a thruster) that the
                              // run without the sine did not
  std::string fault;          // the run diverged (then L is meaningless)
};

// Steps `sim` (built from the analysis config) from `op`; every run starts from op.
InjectionResult inject(Simulation& sim, const LoopState& op, const InjectionSpec& spec);

}  // namespace auvtune::studies::analysis
