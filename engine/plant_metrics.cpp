#include "plant_metrics.hpp"

#include <algorithm>
#include <numbers>
#include <numeric>

namespace auvtune::engine {
namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kTimeTolerance_s = 1e-9;  // the schedule's (MODEL.md "Setpoints")
}  // namespace

PlantMetricsRecorder::PlantMetricsRecorder(const PlantConfig& p, double duration_s,
                                           double control_period_s)
    : period_s_(control_period_s) {
  const auto& pulses = p.disturbance.pulses;
  std::vector<size_t> order(pulses.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return pulses[a].t_start_s < pulses[b].t_start_s; });
  for (size_t k = 0; k < order.size(); ++k) {
    const TorquePulse& tp = pulses[order[k]];
    Window w;
    w.m.index = static_cast<int>(order[k]);
    w.m.t_start_s = tp.t_start_s;
    w.m.t_end_s = tp.t_end_s;
    w.m.torque_Nm = tp.torque_Nm;
    w.t_window_end_s = k + 1 < order.size() ? pulses[order[k + 1]].t_start_s : duration_s;
    windows_.push_back(w);
  }
  if (p.thrusters()) {
    n_thrusters_ = static_cast<int>(p.actuators.thrusters.size());
    at_limit_.assign(static_cast<size_t>(n_thrusters_), 0);
  }
}

void PlantMetricsRecorder::add(const ControlSample& s) {
  ++samples_;
  if (n_thrusters_ > 0) {
    for (int i = 0; i < n_thrusters_; ++i)
      if (s.plant.at_limit_mask & (1u << i)) ++at_limit_[static_cast<size_t>(i)];
    if (s.plant.at_limit_mask) ++any_at_limit_;
  }
  const double err_deg = s.err_rad * kRadToDeg;
  for (Window& w : windows_) {
    if (s.t_s < w.m.t_start_s - kTimeTolerance_s || s.t_s >= w.t_window_end_s - kTimeTolerance_s)
      continue;
    if (!w.started) {
      w.started = true;
      w.m.error_at_start_deg = err_deg;
    }
    w.m.peak_deviation_deg = std::max(w.m.peak_deviation_deg, err_deg);
    w.m.iae_deg_s += err_deg * period_s_;
    if (err_deg > PlantMetrics::kRecoveryBand_deg) w.last_outside_s = s.t_s;
    // The sample that closes the window (its last period ends at the window's end).
    if (s.t_s + period_s_ >= w.t_window_end_s - kTimeTolerance_s) w.m.complete = true;
  }
}

PlantMetrics PlantMetricsRecorder::finish() const {
  PlantMetrics out;
  for (const Window& w : windows_) {
    PulseMetrics m = w.m;
    if (w.last_outside_s < 0.0) {
      m.recovery_s = 0.0;
    } else if (w.last_outside_s + period_s_ < w.t_window_end_s - kTimeTolerance_s) {
      // Back inside from the sample after the last one outside.
      m.recovery_s = w.last_outside_s + period_s_ - m.t_start_s;
    }
    out.pulses.push_back(m);
  }
  out.thrusters = n_thrusters_ > 0;
  for (long n : at_limit_)
    out.thruster_limit_share.push_back(samples_ ? static_cast<double>(n) / samples_ : 0.0);
  out.any_thruster_limit_share = samples_ ? static_cast<double>(any_at_limit_) / samples_ : 0.0;
  return out;
}

}  // namespace auvtune::engine
