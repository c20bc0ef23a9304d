// Step-response and effort metrics of MODEL.md "Metrics", per setpoint segment and axis and
// for the whole run. Streaming: each control sample is added once, so the same recorder gives
// live figures for the running segment and the final table.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "plant_metrics.hpp"
#include "simulation.hpp"

namespace auvtune::engine {

struct AxisMetrics {
  bool defined = false;                  // false when this axis's setpoint did not change
  double step_deg = 0.0;                 // change of the setpoint at the segment start
  std::optional<double> settling_2pct_s; // empty: not settled (or not defined)
  std::optional<double> settling_5pct_s;
  std::optional<double> rise_s;          // 10 % to 90 % of the step
  double overshoot_pct = 0.0;            // beyond the target, in % of |step|
  double steady_state_error_deg = 0.0;   // mean error over the last 0.5 s
  double iae_deg_s = 0.0, ise_deg2_s = 0.0, itae_deg_s2 = 0.0;
};

struct SegmentMetrics {
  int index = 0;
  double t_start_s = 0.0, t_end_s = 0.0;
  Vec3 target_deg = Vec3::Zero();
  std::array<AxisMetrics, 3> axes;       // roll, pitch, yaw (Euler error, wrapped)
  // Whole-attitude figures: settling when every defined axis has settled.
  std::optional<double> settling_2pct_s, settling_5pct_s;
  bool any_axis_defined = false;
  double max_overshoot_pct = 0.0;
  double geodesic_iae_deg_s = 0.0, geodesic_ise_deg2_s = 0.0, geodesic_itae_deg_s2 = 0.0;
  double final_error_deg = 0.0;          // geodesic error at the last sample
  double control_energy_N2m2s = 0.0;     // integral of |tau|^2
  double peak_torque_Nm = 0.0;           // max |tau| (Euclidean)
  Vec3 peak_torque_axis_Nm = Vec3::Zero();
  double saturated_share = 0.0;          // share of samples with a clipped axis
  double contact_share = 0.0;            // share of samples in contact
  long samples = 0;
};

struct RunMetrics {
  std::vector<SegmentMetrics> segments;
  double geodesic_iae_deg_s = 0.0, geodesic_ise_deg2_s = 0.0, geodesic_itae_deg_s2 = 0.0;
  Vec3 iae_axis_deg_s = Vec3::Zero();
  double control_energy_N2m2s = 0.0;
  double peak_torque_Nm = 0.0;
  double saturated_share = 0.0;
  double contact_share = 0.0;
  double max_error_deg = 0.0;
  long samples = 0;
  PlantMetrics plant;  // disturbance pulses and thrusters, when the plant has them (run_to_end)
};

class MetricsRecorder {
 public:
  MetricsRecorder(const SetpointSchedule& schedule, double duration_s, double control_period_s);

  void add(const ControlSample& s);
  // Closes the running segment and returns the whole table (segments reached so far).
  RunMetrics finish();
  // Live view of the running segment (settling figures provisional).
  SegmentMetrics current() const;

 private:
  struct AxisAccum {
    double step_rad = 0.0;
    double inv_step_rad = 0.0;
    bool defined = false;
    double last_outside_2_s = -1.0, last_outside_5_s = -1.0;  // sample time last outside band
    bool last_outside_2 = false, last_outside_5 = false;
    double t10_s = -1.0, t90_s = -1.0;
  };
  void open_segment(int k);
  void close_segment();
  SegmentMetrics snapshot() const;

  const SetpointSchedule& schedule_;
  double duration_s_, period_s_;
  int ss_window_ = 1;                  // samples in the last 0.5 s
  SegmentMetrics seg_;
  Vec3 target_rad_ = Vec3::Zero();     // the running segment's target (roll, pitch, yaw)
  std::array<AxisAccum, 3> acc_;
  std::vector<Vec3> recent_err_rad_;   // ring buffer for the steady-state mean
  long recent_count_ = 0;
  int recent_next_ = 0;                // next slot of the ring
  long saturated_ = 0, contact_ = 0;
  bool open_ = false;
  RunMetrics run_;
  long run_saturated_ = 0, run_contact_ = 0;
};

}  // namespace auvtune::engine
