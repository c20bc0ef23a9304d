// Metrics of the plant's parts (issue 12): the response to each disturbance pulse (peak deviation,
// recovery time, IAE) and the thrusters' share of time at a thrust limit. Streaming, like
// MetricsRecorder: each control sample is added once.
#pragma once

#include <optional>
#include <vector>

#include "simulation.hpp"

namespace auvtune::engine {

// A pulse's window runs from its start to the next pulse's start (or the run's end).
struct PulseMetrics {
  int index = 0;                         // in plant.disturbance.pulses
  double t_start_s = 0.0, t_end_s = 0.0;
  Vec3 torque_Nm = Vec3::Zero();
  double error_at_start_deg = 0.0;       // geodesic error when the pulse came on
  double peak_deviation_deg = 0.0;       // max geodesic error from the setpoint in the window
  // From the pulse's start until the error stays inside kRecoveryBand_deg to the window's end;
  // 0 if it never left the band, empty if it is still outside at the window's end.
  std::optional<double> recovery_s;
  double iae_deg_s = 0.0;                // integral of the geodesic error over the window
  bool complete = false;                 // the run reached the window's end
};

struct PlantMetrics {
  static constexpr double kRecoveryBand_deg = 0.5;
  std::vector<PulseMetrics> pulses;
  std::vector<double> thruster_limit_share;  // per thruster: share of samples clipped
  double any_thruster_limit_share = 0.0;     // share of samples with some thruster clipped
  bool thrusters = false;
};

class PlantMetricsRecorder {
 public:
  PlantMetricsRecorder(const PlantConfig& plant, double duration_s, double control_period_s);
  bool active() const { return !windows_.empty() || n_thrusters_ > 0; }
  void add(const ControlSample& s);
  PlantMetrics finish() const;

 private:
  struct Window {
    PulseMetrics m;
    double t_window_end_s = 0.0;
    double last_outside_s = -1.0;  // last sample time outside the band
    bool started = false;
  };
  std::vector<Window> windows_;
  int n_thrusters_ = 0;
  double period_s_;
  std::vector<long> at_limit_;
  long any_at_limit_ = 0, samples_ = 0;
};

}  // namespace auvtune::engine
