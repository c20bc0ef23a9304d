// The setpoint schedule of MODEL.md "Setpoints (Table 4)": raw steps by default, or a
// minimum-jerk move along the geodesic between consecutive rows.
#pragma once

#include <vector>

#include "controller.hpp"

namespace auvtune::engine {

struct SetpointSample {
  int segment = 0;                 // index of the active schedule row
  double u_d_mps = 0.0;            // desired surge speed
  AttitudeSetpoint attitude;       // R_d(t), w_d, dw_d (in the desired frame)
  Quat q_target_ND;                // the row's attitude, where the segment ends up
  Vec3 euler_d_rad = Vec3::Zero();  // (roll, pitch, yaw) of R_d(t), for display and the CSV
};

class SetpointSchedule {
 public:
  // `q_start_NB` is where segment 0 starts from (the initial attitude).
  SetpointSchedule(std::vector<ScheduleRow> rows, SmoothingConfig smoothing, const Quat& q_start_NB);

  // Row k applies from the first t >= t_k (1e-9 s tolerance); t comes from the step count.
  int segment_at(double t_s) const;
  SetpointSample at(double t_s) const;

  const std::vector<ScheduleRow>& rows() const { return rows_; }
  double segment_start_s(int k) const { return rows_[k].t_s; }
  // Row k's target as (roll, pitch, yaw) in rad; k = -1 gives the start attitude's angles.
  Vec3 target_euler_rad(int k) const;

 private:
  std::vector<ScheduleRow> rows_;
  SmoothingConfig smoothing_;
  Vec3 start_euler_rad_;
  std::vector<Quat> q_target_;  // per row
  std::vector<Vec3> euler_target_rad_;  // per row, canonical angles of q_target_
  std::vector<Quat> q_from_;    // per row: the attitude the transition starts from
  std::vector<Vec3> xi_;        // per row: vee(log(R_d0^T R_d1))
  mutable int last_segment_ = 0;  // lookup hint; changes no result
};

}  // namespace auvtune::engine
