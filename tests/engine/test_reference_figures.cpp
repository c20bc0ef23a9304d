// MODEL.md "What to expect": the reference figures of the paper scenario, and the accuracy
// claim of "Actuation and sampling" (agreement with RK4 at 1 ms to well under 0.1 deg).
#include <gtest/gtest.h>

#include <numbers>

#include "io/config_json.hpp"
#include "runner.hpp"

namespace auvtune::engine {
namespace {

Config paper(ControllerKind kind) {
  Config c = io::load_config({std::string(AUVTUNE_SOURCE_DIR) + "/config", "paper-table4", {}});
  c.controller = kind;
  return c;
}

TEST(ReferenceFigures, AdaptiveSettlesEveryStepWithin0p6sTo2Percent) {
  const RunResult r = run_config(paper(ControllerKind::kAdaptive));
  ASSERT_FALSE(r.fault);
  ASSERT_EQ(r.metrics.segments.size(), 10u);
  int steps = 0;
  for (const auto& s : r.metrics.segments) {
    if (!s.any_axis_defined) continue;  // segment 0 holds the start attitude
    ++steps;
    ASSERT_TRUE(s.settling_2pct_s.has_value()) << "segment " << s.index;
    EXPECT_LT(*s.settling_2pct_s, 0.6) << "segment " << s.index;
    // MODEL.md: "about 0.4 s for every Table 4 step".
    EXPECT_GT(*s.settling_2pct_s, 0.2) << "segment " << s.index;
  }
  EXPECT_EQ(steps, 9);
}

TEST(ReferenceFigures, AdaptiveInertiaEstimatesEndWithin15Percent) {
  const Config cfg = paper(ControllerKind::kAdaptive);
  const RunResult r = run_config(cfg);
  const Vec3& I = cfg.vehicle.inertia_kgm2;
  // Theta = (Ixx, a_p, Iyy, a_q, Izz, a_r), (39).
  EXPECT_NEAR(r.theta_hat_final[0], I.x(), 0.15 * I.x());
  EXPECT_NEAR(r.theta_hat_final[2], I.y(), 0.15 * I.y());
  EXPECT_NEAR(r.theta_hat_final[4], I.z(), 0.15 * I.z());
}

TEST(ReferenceFigures, PidFirstStepWithin5PercentInUnder1s) {
  const RunResult r = run_config(paper(ControllerKind::kPid));
  ASSERT_FALSE(r.fault);
  const SegmentMetrics& first = r.metrics.segments.at(1);  // the step at t = 5 s
  ASSERT_TRUE(first.settling_5pct_s.has_value());
  EXPECT_LT(*first.settling_5pct_s, 1.0);
  // MODEL.md: the slow integrator root (about -k_i/k_p) keeps most 2 % settling times
  // beyond the 5 s segment with the paper's gains.
  int unsettled = 0;
  for (const auto& s : r.metrics.segments) unsettled += s.any_axis_defined && !s.settling_2pct_s;
  EXPECT_GE(unsettled, 5);
}

TEST(ReferenceFigures, PaperScenarioTouchesNoWall) {
  for (auto kind : {ControllerKind::kPid, ControllerKind::kAdaptive}) {
    const RunResult r = run_config(paper(kind));
    EXPECT_EQ(r.contact_steps, 0) << to_string(kind);
    EXPECT_EQ(r.max_penetration_m, 0.0) << to_string(kind);
  }
}

// The attitude at 1 ms agrees with a 4x finer RK4 integration (controller still at 1 kHz, so
// the control law sees the same sampling) to well under 0.1 deg over the whole run.
TEST(ReferenceFigures, AttitudeConvergedInStepSize) {
  for (auto kind : {ControllerKind::kPid, ControllerKind::kAdaptive}) {
    Config coarse = paper(kind), fine = paper(kind);
    fine.physics.dt_s = 0.25e-3;
    std::vector<Quat> q_coarse, q_fine;
    run_config(coarse, [&](const ControlSample& s) { q_coarse.push_back(s.x.q_NB); });
    run_config(fine, [&](const ControlSample& s) { q_fine.push_back(s.x.q_NB); });
    ASSERT_EQ(q_coarse.size(), q_fine.size());
    double worst_deg = 0.0;
    for (size_t i = 0; i < q_coarse.size(); ++i)
      worst_deg = std::max(worst_deg, geodesic_angle(q_coarse[i], q_fine[i]) * 180 / std::numbers::pi);
    EXPECT_LT(worst_deg, 0.01) << to_string(kind);
  }
}

// With smoothing on, w_d and dw_d are the exact derivatives of R_d(t) (MODEL.md: "which gives
// w_d = s' xi and dw_d = s'' xi exactly"): check against central differences.
TEST(ReferenceFigures, SmoothedSetpointRatesAreDerivativesOfTheAttitude) {
  SmoothingConfig sm{true, 1.0};
  SetpointSchedule sched(paper_table4_schedule(), sm, Quat::Identity());
  const double h = 1e-5;
  for (double t : {5.1, 5.5, 5.93, 25.3, 30.7}) {
    const SetpointSample a = sched.at(t - h), b = sched.at(t), c = sched.at(t + h);
    // R_d^T dR_d/dt = [w_d]x: body-of-{d} rate from the finite difference of the attitude.
    const Mat3 dR = (c.attitude.q_ND.toRotationMatrix() - a.attitude.q_ND.toRotationMatrix()) / (2 * h);
    const Vec3 w_fd = vee(b.attitude.q_ND.toRotationMatrix().transpose() * dR);
    EXPECT_LT((w_fd - b.attitude.w_D_radps).norm(), 1e-6) << "t = " << t;
    const Vec3 dw_fd = (c.attitude.w_D_radps - a.attitude.w_D_radps) / (2 * h);
    EXPECT_LT((dw_fd - b.attitude.dw_D_radps2).norm(), 1e-4) << "t = " << t;
  }
  // The move ends on the row's target, with zero rate.
  const SetpointSample end = sched.at(6.0);
  EXPECT_LT(geodesic_angle(end.attitude.q_ND, end.q_target_ND), 1e-12);
  EXPECT_EQ(end.attitude.w_D_radps.norm(), 0.0);
}

// Row k applies from the first control step with t >= t_k (1e-9 s tolerance), t = k dt.
TEST(ReferenceFigures, ScheduleRowsSwitchOnTheStepCount) {
  SetpointSchedule sched(paper_table4_schedule(), {}, Quat::Identity());
  EXPECT_EQ(sched.segment_at(4.999), 0);
  EXPECT_EQ(sched.segment_at(5000 * 1e-3), 1);   // 5.000000000000001 or 4.999999999999999
  EXPECT_EQ(sched.segment_at(5.0 - 5e-10), 1);
  EXPECT_EQ(sched.segment_at(49.999), 9);
}

TEST(ReferenceFigures, SmoothedScheduleStillMeetsTheAdaptiveFigure) {
  Config c = paper(ControllerKind::kAdaptive);
  c.scenario.smoothing = {true, 1.0};
  const RunResult r = run_config(c);
  ASSERT_FALSE(r.fault);
  for (const auto& s : r.metrics.segments) {
    if (!s.any_axis_defined) continue;
    // Metrics measure against the row's target, so a 1 s move settles after about 1 s.
    ASSERT_TRUE(s.settling_2pct_s.has_value()) << s.index;
    EXPECT_LT(*s.settling_2pct_s, 1.6) << s.index;
    EXPECT_LT(s.max_overshoot_pct, 1.0) << s.index;
  }
}

}  // namespace
}  // namespace auvtune::engine
