#include "setpoint_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace auvtune::engine {
namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRowTimeTolerance_s = 1e-9;
}  // namespace

SetpointSchedule::SetpointSchedule(std::vector<ScheduleRow> rows, SmoothingConfig smoothing,
                                   const Quat& q_start_NB)
    : rows_(std::move(rows)), smoothing_(smoothing) {
  start_euler_rad_ = euler_zyx_from_quat(q_start_NB);
  Quat from = q_start_NB.normalized();
  for (const auto& r : rows_) {
    const Quat target =
        quat_from_euler_zyx(r.phi_deg * kDegToRad, r.theta_deg * kDegToRad, r.psi_deg * kDegToRad);
    q_from_.push_back(from);
    q_target_.push_back(target);
    euler_target_rad_.push_back(euler_zyx_from_quat(target));
    xi_.push_back(so3_log(from.toRotationMatrix().transpose() * target.toRotationMatrix()));
    from = target;
  }
}

int SetpointSchedule::segment_at(double t_s) const {
  // Runs ask in increasing time: the last answer, or the next row, is almost always right.
  const int n = static_cast<int>(rows_.size());
  const int k = last_segment_;
  if (k < n && t_s + kRowTimeTolerance_s >= rows_[k].t_s &&
      (k + 1 == n || t_s + kRowTimeTolerance_s < rows_[k + 1].t_s)) {
    return k;
  }
  const auto it = std::upper_bound(rows_.begin(), rows_.end(), t_s + kRowTimeTolerance_s,
                                   [](double t, const ScheduleRow& r) { return t < r.t_s; });
  last_segment_ = std::max(0, static_cast<int>(it - rows_.begin()) - 1);
  return last_segment_;
}

Vec3 SetpointSchedule::target_euler_rad(int k) const {
  if (k < 0) return start_euler_rad_;
  const auto& r = rows_[k];
  return Vec3(r.phi_deg, r.theta_deg, r.psi_deg) * kDegToRad;
}

SetpointSample SetpointSchedule::at(double t_s) const {
  SetpointSample s;
  s.segment = segment_at(t_s);
  s.u_d_mps = rows_[s.segment].u_mps;
  s.q_target_ND = q_target_[s.segment];
  s.attitude.q_ND = s.q_target_ND;
  s.euler_d_rad = euler_target_rad_[s.segment];
  if (!smoothing_.enabled) return s;  // raw step: w_d = 0, dw_d = 0

  const double T = smoothing_.duration_s;
  const double tau = (t_s - rows_[s.segment].t_s) / T;
  if (tau >= 1.0) return s;
  const double tau_c = std::max(tau, 0.0);
  // Minimum-jerk s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its exact time derivatives.
  const double t2 = tau_c * tau_c, t3 = t2 * tau_c;
  const double sv = t3 * (10.0 - 15.0 * tau_c + 6.0 * t2);
  const double sd = 30.0 * t2 * (1.0 - 2.0 * tau_c + t2) / T;
  const double sdd = 60.0 * tau_c * (1.0 - 3.0 * tau_c + 2.0 * t2) / (T * T);
  const Vec3& xi = xi_[s.segment];
  // R_d(t) = R_d0 exp(s [xi]x): w_d = s' xi and dw_d = s'' xi in the desired frame.
  s.attitude.q_ND = Quat(q_from_[s.segment].toRotationMatrix() * so3_exp(sv * xi));
  s.attitude.q_ND.normalize();
  s.attitude.w_D_radps = sd * xi;
  s.attitude.dw_D_radps2 = sdd * xi;
  s.euler_d_rad = euler_zyx_from_quat(s.attitude.q_ND);
  return s;
}

}  // namespace auvtune::engine
