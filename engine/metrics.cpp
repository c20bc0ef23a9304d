#include "metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace auvtune::engine {
namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kMinBand_rad = 0.1 * std::numbers::pi / 180.0;  // settling band floor 0.1 deg
constexpr double kSteadyWindow_s = 0.5;
}  // namespace

MetricsRecorder::MetricsRecorder(const SetpointSchedule& schedule, double duration_s,
                                 double control_period_s)
    : schedule_(schedule), duration_s_(duration_s), period_s_(control_period_s) {
  ss_window_ = std::max(1, static_cast<int>(std::lround(kSteadyWindow_s / period_s_)));
  recent_err_rad_.resize(ss_window_);
}

void MetricsRecorder::open_segment(int k) {
  seg_ = {};
  seg_.index = k;
  seg_.t_start_s = schedule_.segment_start_s(k);
  const int n = static_cast<int>(schedule_.rows().size());
  seg_.t_end_s = k + 1 < n ? schedule_.segment_start_s(k + 1) : duration_s_;
  const Vec3 target = schedule_.target_euler_rad(k);
  const Vec3 before = schedule_.target_euler_rad(k - 1);
  seg_.target_deg = target * kRadToDeg;
  target_rad_ = target;
  for (int a = 0; a < 3; ++a) {
    acc_[a] = {};
    acc_[a].step_rad = wrap_pi(target[a] - before[a]);
    acc_[a].defined = std::abs(acc_[a].step_rad) > 1e-9;
    acc_[a].inv_step_rad = acc_[a].defined ? 1.0 / acc_[a].step_rad : 0.0;
    seg_.axes[a].defined = acc_[a].defined;
    seg_.axes[a].step_deg = acc_[a].step_rad * kRadToDeg;
    seg_.any_axis_defined |= acc_[a].defined;
  }
  recent_count_ = 0;
  recent_next_ = 0;
  saturated_ = contact_ = 0;
  open_ = true;
}

void MetricsRecorder::add(const ControlSample& s) {
  if (!open_ || s.setpoint.segment != seg_.index) {
    if (open_) close_segment();
    open_segment(s.setpoint.segment);
  }
  const double dt = period_s_;
  const double t_rel = s.t_s - seg_.t_start_s;
  Vec3 err;
  for (int a = 0; a < 3; ++a) err[a] = wrap_pi(s.euler_rad[a] - target_rad_[a]);

  for (int a = 0; a < 3; ++a) {
    AxisMetrics& m = seg_.axes[a];
    AxisAccum& c = acc_[a];
    const double e = std::abs(err[a]);
    m.iae_deg_s += e * kRadToDeg * dt;
    m.ise_deg2_s += e * e * kRadToDeg * kRadToDeg * dt;
    m.itae_deg_s2 += t_rel * e * kRadToDeg * dt;
    if (!c.defined) continue;
    const double step_abs = std::abs(c.step_rad);
    c.last_outside_2 = e > std::max(0.02 * step_abs, kMinBand_rad);
    c.last_outside_5 = e > std::max(0.05 * step_abs, kMinBand_rad);
    if (c.last_outside_2) c.last_outside_2_s = t_rel;
    if (c.last_outside_5) c.last_outside_5_s = t_rel;
    // Progress towards the target: 0 at the previous setpoint, 1 on target.
    const double progress = 1.0 + err[a] * c.inv_step_rad;
    if (c.t10_s < 0.0 && progress >= 0.1) c.t10_s = t_rel;
    if (c.t90_s < 0.0 && progress >= 0.9) c.t90_s = t_rel;
    m.overshoot_pct = std::max(m.overshoot_pct, 100.0 * (progress - 1.0));
  }
  recent_err_rad_[recent_next_] = err;
  if (++recent_next_ == ss_window_) recent_next_ = 0;
  ++recent_count_;

  const double geo_deg = s.err_rad * kRadToDeg;
  seg_.geodesic_iae_deg_s += geo_deg * dt;
  seg_.geodesic_ise_deg2_s += geo_deg * geo_deg * dt;
  seg_.geodesic_itae_deg_s2 += t_rel * geo_deg * dt;
  seg_.final_error_deg = geo_deg;
  seg_.control_energy_N2m2s += s.tau_B_Nm.squaredNorm() * dt;
  seg_.peak_torque_Nm = std::max(seg_.peak_torque_Nm, s.tau_B_Nm.norm());
  seg_.peak_torque_axis_Nm = seg_.peak_torque_axis_Nm.cwiseMax(s.tau_B_Nm.cwiseAbs());
  saturated_ += s.saturated;
  contact_ += s.contact;
  ++seg_.samples;
  run_.max_error_deg = std::max(run_.max_error_deg, geo_deg);
}

SegmentMetrics MetricsRecorder::snapshot() const {
  SegmentMetrics out = seg_;
  if (out.samples == 0) return out;
  const long n = std::min<long>(recent_count_, ss_window_);
  Vec3 mean = Vec3::Zero();
  for (long i = 0; i < n; ++i) mean += recent_err_rad_[i];
  mean /= static_cast<double>(n);
  bool all_2 = true, all_5 = true;
  double worst_2 = 0.0, worst_5 = 0.0;
  for (int a = 0; a < 3; ++a) {
    AxisMetrics& m = out.axes[a];
    const AxisAccum& c = acc_[a];
    m.steady_state_error_deg = mean[a] * kRadToDeg;
    if (!c.defined) continue;
    // Settled when the error stays in the band to the end: the first sample after the last
    // one outside. A segment whose last sample is outside has not settled.
    if (!c.last_outside_2) m.settling_2pct_s = c.last_outside_2_s < 0 ? 0.0 : c.last_outside_2_s + period_s_;
    if (!c.last_outside_5) m.settling_5pct_s = c.last_outside_5_s < 0 ? 0.0 : c.last_outside_5_s + period_s_;
    if (c.t10_s >= 0.0 && c.t90_s >= 0.0) m.rise_s = c.t90_s - c.t10_s;
    out.max_overshoot_pct = std::max(out.max_overshoot_pct, m.overshoot_pct);
    all_2 &= m.settling_2pct_s.has_value();
    all_5 &= m.settling_5pct_s.has_value();
    if (m.settling_2pct_s) worst_2 = std::max(worst_2, *m.settling_2pct_s);
    if (m.settling_5pct_s) worst_5 = std::max(worst_5, *m.settling_5pct_s);
  }
  if (out.any_axis_defined && all_2) out.settling_2pct_s = worst_2;
  if (out.any_axis_defined && all_5) out.settling_5pct_s = worst_5;
  out.saturated_share = static_cast<double>(saturated_) / out.samples;
  out.contact_share = static_cast<double>(contact_) / out.samples;
  return out;
}

SegmentMetrics MetricsRecorder::current() const { return snapshot(); }

void MetricsRecorder::close_segment() {
  const SegmentMetrics s = snapshot();
  run_.segments.push_back(s);
  run_.geodesic_iae_deg_s += s.geodesic_iae_deg_s;
  run_.geodesic_ise_deg2_s += s.geodesic_ise_deg2_s;
  run_.geodesic_itae_deg_s2 += s.geodesic_itae_deg_s2;
  for (int a = 0; a < 3; ++a) run_.iae_axis_deg_s[a] += s.axes[a].iae_deg_s;
  run_.control_energy_N2m2s += s.control_energy_N2m2s;
  run_.peak_torque_Nm = std::max(run_.peak_torque_Nm, s.peak_torque_Nm);
  run_.samples += s.samples;
  run_saturated_ += saturated_;
  run_contact_ += contact_;
  open_ = false;
}

RunMetrics MetricsRecorder::finish() {
  if (open_) close_segment();
  RunMetrics out = run_;
  if (out.samples > 0) {
    out.saturated_share = static_cast<double>(run_saturated_) / out.samples;
    out.contact_share = static_cast<double>(run_contact_) / out.samples;
  }
  return out;
}

}  // namespace auvtune::engine
