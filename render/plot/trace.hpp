// One run's time series as the figures take it: SI inside, degrees only when drawn.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "simulation.hpp"

namespace auvtune::render {

struct RunTrace {
  std::string label;                         // legend name, e.g. "PID", "adaptive"
  std::vector<double> t_s;                   // sample times, non-decreasing
  std::vector<Eigen::Vector3d> euler_rad;    // actual (roll, pitch, yaw), ZYX
  std::vector<Eigen::Vector3d> euler_d_rad;  // desired (roll, pitch, yaw) of R_d(t)
  std::vector<Eigen::Vector3d> w_B_radps;    // body rates (p, q, r)
  std::vector<Eigen::Vector3d> tau_B_Nm;     // saturated control moments
  double torque_limit_Nm = 50.0;             // the saturation drawn as +-lines, > 0
};

// The control samples of a run (engine::run_config's callback) as a trace.
RunTrace trace_from_samples(std::string label, const std::vector<engine::ControlSample>& samples,
                            double torque_limit_Nm = 50.0);

// Throws std::invalid_argument naming the trace and the field: a series whose length differs
// from t_s, an empty t_s, times that go backwards, a torque limit that is not positive and
// finite. Non-finite samples are accepted: the figures leave a gap there.
void validate_trace(const RunTrace& trace);

}  // namespace auvtune::render
