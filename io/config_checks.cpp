// The checks across fields of a Config (after each field's own range): schedule order and
// pitch, the control period against physics.dt, the start inside the tank, smoothing against
// the segments, and the plant's (unit thruster directions, thrust ranges, pulse times).
#include <cmath>

#include "io/config_detail.hpp"
#include "io/config_json.hpp"
#include "so3.hpp"

namespace auvtune::io {
using namespace detail;

void validate_schedule(const std::vector<ScheduleRow>& rows, const SmoothingConfig& smoothing,
                       double end_s, const std::string& path) {
  const std::string p = path.empty() ? "schedule" : path;
  if (rows.front().t_s != 0.0) {
    fail(p + "[0].t", "= " + fmt_num(rows.front().t_s) +
                          " must be 0; valid: the first row starts at 0 s");
  }
  for (size_t i = 1; i < rows.size(); ++i) {
    if (!(rows[i].t_s > rows[i - 1].t_s)) {
      fail(p + "[" + std::to_string(i) + "].t",
           "= " + fmt_num(rows[i].t_s) + " is not after the previous row (" +
               fmt_num(rows[i - 1].t_s) + " s); valid: strictly increasing start times");
    }
  }
  if (!smoothing.enabled) return;
  for (size_t i = 0; i < rows.size(); ++i) {
    const double end = i + 1 < rows.size() ? rows[i + 1].t_s : end_s;
    if (smoothing.duration_s > end - rows[i].t_s + 1e-9) {
      const std::string sp = path.empty() ? "smoothing" : path.substr(0, path.rfind('.') + 1) + "smoothing";
      fail(sp + ".duration", "= " + fmt_num(smoothing.duration_s) + " is longer than segment " +
                                 std::to_string(i) + "; valid: (0, " +
                                 fmt_num(end - rows[i].t_s) + "] s");
    }
  }
}

void validate_plant(const PlantConfig& p, const std::string& path) {
  const auto& th = p.actuators.thrusters;
  for (size_t i = 0; i < th.size(); ++i) {
    const std::string at = path + ".actuators.thrusters[" + std::to_string(i) + "]";
    const double n = th[i].direction.norm();
    if (std::abs(n - 1.0) > 1e-6) {
      fail(at + ".direction", "has length " + fmt_num(n) +
                                  "; valid: a unit vector (length 1 within 1e-6)");
    }
    if (!(th[i].min_N < th[i].max_N)) {
      fail(at + ".min_N", "= " + fmt_num(th[i].min_N) + " is not below max_N = " +
                              fmt_num(th[i].max_N) + "; valid: min_N < max_N");
    }
  }
  const auto& pulses = p.disturbance.pulses;
  for (size_t i = 0; i < pulses.size(); ++i) {
    if (!(pulses[i].t_end_s > pulses[i].t_start_s)) {
      fail(path + ".disturbance.pulses[" + std::to_string(i) + "].t_end",
           "= " + fmt_num(pulses[i].t_end_s) + " is not after t_start = " +
               fmt_num(pulses[i].t_start_s) + "; valid: > t_start s");
    }
  }
}

void validate(const Config& c) {
  validate_plant(c.plant);
  if (c.controllers.adaptive.restoring_theta0 > c.controllers.adaptive.restoring_theta_max) {
    fail("controllers.adaptive.restoring_theta0",
         "= " + fmt_num(c.controllers.adaptive.restoring_theta0) +
             " is above restoring_theta_max; valid: [0, " +
             fmt_num(c.controllers.adaptive.restoring_theta_max) + "] N m");
  }
  const auto& s = c.scenario;
  validate_schedule(s.schedule, s.smoothing, s.duration_s, "scenario.schedule");
  if (!(s.schedule.back().t_s < s.duration_s)) {
    fail("scenario.duration", "= " + fmt_num(s.duration_s) +
                                  " ends before the last schedule row; valid: > " +
                                  fmt_num(s.schedule.back().t_s) + " s");
  }
  if (std::abs(s.initial.euler_deg[1]) > 90.0) {
    fail("scenario.initial.euler_deg[1]", "= " + fmt_num(s.initial.euler_deg[1]) +
                                              " is out of range; valid: [-90, 90] deg");
  }
  const double steps = s.duration_s / c.physics.dt_s;
  if (steps > 1e9) {
    fail("scenario.duration", "= " + fmt_num(s.duration_s) + " s at physics.dt = " +
                                  fmt_num(c.physics.dt_s) + " s is " + fmt_num(steps) +
                                  " steps; valid: at most 1e9 steps (duration <= " +
                                  fmt_num(1e9 * c.physics.dt_s) + " s)");
  }
  const double period = 1.0 / c.controllers.rate_hz;
  const double ratio = period / c.physics.dt_s;
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6) {
    fail("controllers.rate_hz",
         "= " + fmt_num(c.controllers.rate_hz) + " gives a control period of " +
             fmt_num(period) + " s, not a whole multiple of physics.dt = " +
             fmt_num(c.physics.dt_s) + " s; valid: 1/(n dt) Hz for whole n >= 1, at most " +
             fmt_num(1.0 / c.physics.dt_s) + " Hz");
  }
  for (int i = 0; i < 6; ++i) {
    if (c.controllers.adaptive.theta0[i] > c.controllers.adaptive.theta_max[i]) {
      fail("controllers.adaptive.theta0[" + std::to_string(i) + "]",
           "= " + fmt_num(c.controllers.adaptive.theta0[i]) + " is above theta_max; valid: [0, " +
               fmt_num(c.controllers.adaptive.theta_max[i]) + "]");
    }
  }
  // The vehicle must start inside the tank: its rotated box (bounding AABB) within the walls.
  const Mat3 R = rot_from_euler_zyx(s.initial.euler_deg[0] * M_PI / 180.0,
                                    s.initial.euler_deg[1] * M_PI / 180.0,
                                    s.initial.euler_deg[2] * M_PI / 180.0);
  const Vec3 half_box = R.cwiseAbs() * (0.5 * c.vehicle.size_m);
  const Vec3 offset = (s.initial.position_m - c.tank.center_m).cwiseAbs() + half_box;
  for (int i = 0; i < 3; ++i) {
    if (offset[i] > 0.5 * c.tank.size_m[i]) {
      fail("scenario.initial.position[" + std::to_string(i) + "]",
           "= " + fmt_num(s.initial.position_m[i]) + " puts the vehicle outside the tank; valid: [" +
               fmt_num(c.tank.center_m[i] - 0.5 * c.tank.size_m[i] + half_box[i]) + ", " +
               fmt_num(c.tank.center_m[i] + 0.5 * c.tank.size_m[i] - half_box[i]) + "] m");
    }
  }
}

}  // namespace auvtune::io
