// Tests of the step-response and effort metrics (engine/metrics.hpp, MODEL.md "Metrics") on
// synthetic signals with closed-form answers: a first-order step, a second-order underdamped step,
// a late excursion from the band, and segments without a step. Each sampled figure is checked
// against its continuous value with a tolerance derived from the sample period dt:
//   - a time found at a sample (settling, the 10 % and 90 % crossings) lies in [t*, t* + dt),
//     so settling is in [t*, t* + dt) and a rise time (a difference of two) within dt;
//   - an integral is a left Riemann sum at the samples, off by at most dt x (total variation of
//     the integrand), i.e. dt |f(0) - f(L)| for a monotone integrand;
//   - a peak taken at the samples is off by at most (1/8) |y''(t_p)| dt^2.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "metrics.hpp"

namespace auvtune::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kE = std::numbers::e;

// One sample of a synthetic run on the pitch axis: the pitch error e (actual minus target, rad)
// and the torque; roll and yaw sit on their targets, so the geodesic error is |e|.
struct PitchSample {
  double error_rad = 0.0;
  Vec3 tau_B_Nm = Vec3::Zero();
  bool saturated = false;
  bool contact = false;
};
using PitchSignal = std::function<PitchSample(int segment, double t_rel_s)>;

// Feeds a recorder the samples t = k dt, k = 0 .. duration/dt - 1, as Simulation makes them
// (the time from the step count, the segment from the schedule), starting level.
RunMetrics Record(const std::vector<ScheduleRow>& rows, double duration_s, double dt_s,
                  const PitchSignal& signal) {
  const SetpointSchedule schedule(rows, SmoothingConfig{}, Quat::Identity());
  MetricsRecorder recorder(schedule, duration_s, dt_s);
  const long n = std::lround(duration_s / dt_s);
  for (long k = 0; k < n; ++k) {
    ControlSample s;
    s.step = k;
    s.t_s = k * dt_s;
    s.setpoint = schedule.at(s.t_s);
    const int seg = s.setpoint.segment;
    const PitchSample p = signal(seg, s.t_s - schedule.segment_start_s(seg));
    s.euler_rad = schedule.target_euler_rad(seg) + Vec3(0.0, p.error_rad, 0.0);
    s.euler_d_rad = schedule.target_euler_rad(seg);
    s.err_rad = std::abs(p.error_rad);
    s.tau_B_Nm = p.tau_B_Nm;
    s.saturated = p.saturated;
    s.contact = p.contact;
    recorder.add(s);
  }
  return recorder.finish();
}

// A single pitch step from level: one row at t = 0.
std::vector<ScheduleRow> PitchStep(double theta_deg) { return {{0.0, 0.0, 0.0, theta_deg, 0.0}}; }

void ExpectTimeInSampleAfter(const std::optional<double>& measured, double exact_s, double dt_s,
                             const char* what) {
  ASSERT_TRUE(measured.has_value()) << what << ": not settled, expected " << exact_s << " s";
  EXPECT_GE(*measured, exact_s - 1e-12) << what;
  EXPECT_LT(*measured, exact_s + dt_s) << what;
}

// ---------------------------------------------------------------------------------------------
// First-order step y = A (1 - e^{-t/T}): the error is -A e^{-t/T}.

class MetricsFirstOrderStep : public ::testing::TestWithParam<double> {};

TEST_P(MetricsFirstOrderStep, EveryMetricMatchesItsClosedForm) {
  const double dt = GetParam();
  const double A_deg = 30.0, T = 1.0, L = 5.0;  // a Table 4 segment, settled before its end
  const double A = A_deg * kDegToRad;
  const double tau0_Nm = 40.0, sat_Nm = 30.0;  // "saturated" while the torque is above 30 N m
  const RunMetrics run = Record(PitchStep(A_deg), L, dt, [&](int, double t) {
    PitchSample p;
    p.error_rad = -A * std::exp(-t / T);
    p.tau_B_Nm = Vec3(0.0, tau0_Nm * std::exp(-t / T), 0.0);
    p.saturated = p.tau_B_Nm.y() > sat_Nm;
    return p;
  });
  ASSERT_EQ(run.segments.size(), 1u);
  const SegmentMetrics& seg = run.segments[0];
  const AxisMetrics& pitch = seg.axes[1];
  ASSERT_TRUE(pitch.defined);
  EXPECT_DOUBLE_EQ(pitch.step_deg, A_deg);
  EXPECT_EQ(seg.samples, std::lround(L / dt));

  // Bands 2 % and 5 % of 30 deg (0.6 and 1.5 deg, above the 0.1 deg floor): A e^{-t/T} = band A
  // at t = T ln(1/band).
  ExpectTimeInSampleAfter(pitch.settling_2pct_s, T * std::log(50.0), dt, "2 %");
  ExpectTimeInSampleAfter(pitch.settling_5pct_s, T * std::log(20.0), dt, "5 %");
  ASSERT_TRUE(pitch.rise_s.has_value());
  EXPECT_NEAR(*pitch.rise_s, T * std::log(9.0), dt);  // t90 - t10 = T ln 10 - T ln(10/9)
  EXPECT_DOUBLE_EQ(pitch.overshoot_pct, 0.0);         // monotone from below
  // The whole attitude settles with its one defined axis.
  EXPECT_EQ(seg.settling_2pct_s, pitch.settling_2pct_s);
  EXPECT_EQ(seg.settling_5pct_s, pitch.settling_5pct_s);

  // Steady-state error: the mean of -A e^{-t/T} over the last W = 0.5 s (signed).
  const double W = 0.5;
  const double fall = std::exp(-(L - W) / T) - std::exp(-L / T);
  EXPECT_NEAR(pitch.steady_state_error_deg, -A_deg * T / W * fall, A_deg * fall * dt / W);

  // Error integrals over the segment (deg): IAE = A T (1 - e^{-L/T}),
  // ISE = A^2 T/2 (1 - e^{-2L/T}), ITAE = A T^2 (1 - e^{-L/T} (1 + L/T)). |e| and e^2 fall
  // monotonically; t |e| rises to A T/e at t = T and falls after, total variation < 2 A T/e.
  const double iae = A_deg * T * (1.0 - std::exp(-L / T));
  const double ise = A_deg * A_deg * T / 2.0 * (1.0 - std::exp(-2.0 * L / T));
  const double itae = A_deg * T * T * (1.0 - std::exp(-L / T) * (1.0 + L / T));
  EXPECT_NEAR(pitch.iae_deg_s, iae, A_deg * dt);
  EXPECT_NEAR(pitch.ise_deg2_s, ise, A_deg * A_deg * dt);
  EXPECT_NEAR(pitch.itae_deg_s2, itae, 2.0 * A_deg * T / kE * dt);
  // A one-axis error: the geodesic figures are the same integrals.
  EXPECT_NEAR(seg.geodesic_iae_deg_s, iae, A_deg * dt);
  EXPECT_NEAR(seg.geodesic_ise_deg2_s, ise, A_deg * A_deg * dt);
  EXPECT_NEAR(seg.geodesic_itae_deg_s2, itae, 2.0 * A_deg * T / kE * dt);
  EXPECT_NEAR(seg.final_error_deg, A_deg * std::exp(-(L - dt) / T), 1e-9);

  // Axes whose setpoint did not change have no step metrics; their error integrals are 0 here.
  for (int a : {0, 2}) {
    EXPECT_FALSE(seg.axes[a].defined) << a;
    EXPECT_FALSE(seg.axes[a].settling_2pct_s.has_value()) << a;
    EXPECT_FALSE(seg.axes[a].settling_5pct_s.has_value()) << a;
    EXPECT_FALSE(seg.axes[a].rise_s.has_value()) << a;
    EXPECT_DOUBLE_EQ(seg.axes[a].iae_deg_s, 0.0) << a;
  }

  // Effort: energy = tau0^2 T/2 (1 - e^{-2L/T}); peak tau0 at t = 0; saturated while
  // t < T ln(tau0 / 30 N m), which the samples resolve to one sample.
  EXPECT_NEAR(seg.control_energy_N2m2s,
              tau0_Nm * tau0_Nm * T / 2.0 * (1.0 - std::exp(-2.0 * L / T)), tau0_Nm * tau0_Nm * dt);
  EXPECT_DOUBLE_EQ(seg.peak_torque_Nm, tau0_Nm);
  EXPECT_DOUBLE_EQ(seg.peak_torque_axis_Nm.y(), tau0_Nm);
  EXPECT_DOUBLE_EQ(seg.peak_torque_axis_Nm.x(), 0.0);
  EXPECT_NEAR(seg.saturated_share, T * std::log(tau0_Nm / sat_Nm) / L, dt / L);
  EXPECT_DOUBLE_EQ(seg.contact_share, 0.0);

  // One segment: the run's totals are the segment's.
  EXPECT_DOUBLE_EQ(run.geodesic_iae_deg_s, seg.geodesic_iae_deg_s);
  EXPECT_DOUBLE_EQ(run.iae_axis_deg_s.y(), pitch.iae_deg_s);
  EXPECT_DOUBLE_EQ(run.control_energy_N2m2s, seg.control_energy_N2m2s);
  EXPECT_DOUBLE_EQ(run.saturated_share, seg.saturated_share);
  EXPECT_DOUBLE_EQ(run.max_error_deg, A_deg);
  EXPECT_EQ(run.samples, seg.samples);
}

// The default control period (1 kHz) and a slower one: the tolerances scale with dt.
INSTANTIATE_TEST_SUITE_P(ControlPeriods, MetricsFirstOrderStep, ::testing::Values(1e-3, 4e-3));

// ---------------------------------------------------------------------------------------------
// Second-order underdamped step:
//   y = A (1 - e^{-zeta w_n t} sin(w_d t + acos zeta) / sqrt(1 - zeta^2)).

struct SecondOrder {
  double zeta, wn;
  double wd() const { return wn * std::sqrt(1.0 - zeta * zeta); }
  // y / A.
  double progress(double t) const {
    return 1.0 - std::exp(-zeta * wn * t) * std::sin(wd() * t + std::acos(zeta)) /
                     std::sqrt(1.0 - zeta * zeta);
  }
  // The first t in [lo, hi] where progress reaches `level` (progress - level changes sign once).
  double crossing(double level, double lo, double hi) const {
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (progress(mid) < level ? lo : hi) = mid;
    }
    return hi;
  }
  // The continuous settling time: the end of the last interval with |1 - y/A| > band before L.
  double settling(double band, double L) const {
    const double h = 1e-5;
    double t = L;
    while (t > 0.0 && std::abs(1.0 - progress(t)) <= band) t -= h;
    double lo = t, hi = t + h;  // outside at lo, inside at hi
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (std::abs(1.0 - progress(mid)) > band ? lo : hi) = mid;
    }
    return hi;
  }
};

TEST(MetricsSecondOrderStep, OvershootRiseAndSettlingMatchTheClosedForm) {
  const double dt = 1e-3, A_deg = 20.0, L = 5.0;
  const SecondOrder sys{0.4, 6.0};
  const RunMetrics run = Record(PitchStep(A_deg), L, dt, [&](int, double t) {
    PitchSample p;
    p.error_rad = (sys.progress(t) - 1.0) * A_deg * kDegToRad;
    return p;
  });
  const AxisMetrics& pitch = run.segments.at(0).axes[1];
  ASSERT_TRUE(pitch.defined);

  // Overshoot exp(-zeta pi / sqrt(1 - zeta^2)), at t_p = pi / w_d; there y'' = -w_n^2 A M_p.
  const double Mp = std::exp(-sys.zeta * kPi / std::sqrt(1.0 - sys.zeta * sys.zeta));
  EXPECT_NEAR(Mp, 0.2538, 1e-4);  // about 25 % for zeta = 0.4
  EXPECT_NEAR(pitch.overshoot_pct, 100.0 * Mp, 100.0 * sys.wn * sys.wn * Mp * dt * dt / 8.0 + 1e-9);
  EXPECT_DOUBLE_EQ(run.segments[0].max_overshoot_pct, pitch.overshoot_pct);

  // Rise: y rises monotonically up to t_p, so the 10 % and 90 % crossings are unique there.
  const double tp = kPi / sys.wd();
  const double rise = sys.crossing(0.9, 0.0, tp) - sys.crossing(0.1, 0.0, tp);
  ASSERT_TRUE(pitch.rise_s.has_value());
  EXPECT_NEAR(*pitch.rise_s, rise, dt);

  // Settling: after the last swing out of the band, not the first entry into it.
  const double ts2 = sys.settling(0.02, L), ts5 = sys.settling(0.05, L);
  EXPECT_GT(ts2, sys.crossing(0.98, 0.0, tp)) << "the ring-down leaves the 2 % band again";
  ExpectTimeInSampleAfter(pitch.settling_2pct_s, ts2, dt, "2 %");
  ExpectTimeInSampleAfter(pitch.settling_5pct_s, ts5, dt, "5 %");
  // A check of the reference itself: the error is inside its envelope
  // e^{-zeta w_n t} / sqrt(1 - zeta^2), which enters the 2 % band later.
  EXPECT_LT(ts2,
            std::log(1.0 / (0.02 * std::sqrt(1.0 - sys.zeta * sys.zeta))) / (sys.zeta * sys.wn));
}

// ---------------------------------------------------------------------------------------------
// Leaving the band near the end of the segment (MODEL.md: settled when the error stays inside
// max(band |step|, 0.1 deg) to the end of the segment).

// First order (T = 0.5 s, inside 2 % from 1.96 s) with `bump_deg` added over [from, to).
RunMetrics FirstOrderWithBump(double bump_deg, double from_s, double to_s) {
  const double A_deg = 30.0, T = 0.5;
  return Record(PitchStep(A_deg), 5.0, 1e-3, [=](int, double t) {
    PitchSample p;
    p.error_rad = -A_deg * kDegToRad * std::exp(-t / T);
    if (t >= from_s - 1e-9 && t < to_s - 1e-9) p.error_rad += bump_deg * kDegToRad;
    return p;
  });
}

TEST(MetricsSettlingExcursion, SettlingIsAfterTheLastExcursion) {
  // 1 deg is outside the 2 % band (0.6 deg) and inside the 5 % band (1.5 deg).
  const RunMetrics run = FirstOrderWithBump(1.0, 4.2, 4.3);
  const SegmentMetrics& seg = run.segments.at(0);
  const AxisMetrics& pitch = seg.axes[1];
  ASSERT_TRUE(pitch.settling_2pct_s.has_value());
  EXPECT_NEAR(*pitch.settling_2pct_s, 4.3, 1e-9) << "the first sample after the excursion";
  ExpectTimeInSampleAfter(pitch.settling_5pct_s, 0.5 * std::log(20.0), 1e-3, "5 %");
  ASSERT_TRUE(seg.settling_2pct_s.has_value());
  EXPECT_NEAR(*seg.settling_2pct_s, 4.3, 1e-9);
  // Beyond the target is overshoot, whenever it happens: 100 (1 deg - 30 e^{-t/T}) / 30 deg at
  // the excursion's last sample.
  EXPECT_NEAR(pitch.overshoot_pct, 100.0 * (1.0 - 30.0 * std::exp(-4.299 / 0.5)) / 30.0, 1e-9);

  // 2 deg leaves both bands.
  const RunMetrics both = FirstOrderWithBump(2.0, 4.2, 4.3);
  EXPECT_NEAR(both.segments.at(0).axes[1].settling_2pct_s.value_or(-1.0), 4.3, 1e-9);
  EXPECT_NEAR(both.segments.at(0).axes[1].settling_5pct_s.value_or(-1.0), 4.3, 1e-9);
}

TEST(MetricsSettlingExcursion, EndingOutsideTheBandIsNotSettled) {
  for (const double from_s : {4.9, 4.999}) {  // the last 100 samples, and the last one alone
    const RunMetrics run = FirstOrderWithBump(1.0, from_s, 5.0);
    const SegmentMetrics& seg = run.segments.at(0);
    EXPECT_FALSE(seg.axes[1].settling_2pct_s.has_value()) << from_s;
    EXPECT_FALSE(seg.settling_2pct_s.has_value()) << from_s;
    // Still inside 5 %: settled there, long before.
    ExpectTimeInSampleAfter(seg.axes[1].settling_5pct_s, 0.5 * std::log(20.0), 1e-3, "5 %");
    ExpectTimeInSampleAfter(seg.settling_5pct_s, 0.5 * std::log(20.0), 1e-3, "5 %");
  }
}

TEST(MetricsSettlingExcursion, BandHasAFloorOfOneTenthDegree) {
  // A 2 deg step: 2 % would be 0.04 deg, the floor makes it 0.1 deg. With T = 0.5 s the error
  // 2 e^{-t/T} deg reaches 0.1 deg at T ln 20 (the 5 % time, whose band is 0.1 deg too).
  const double T = 0.5;
  const RunMetrics run = Record(PitchStep(2.0), 5.0, 1e-3, [=](int, double t) {
    return PitchSample{-2.0 * kDegToRad * std::exp(-t / T)};
  });
  const AxisMetrics& pitch = run.segments.at(0).axes[1];
  ExpectTimeInSampleAfter(pitch.settling_2pct_s, T * std::log(20.0), 1e-3, "2 % (floor)");
  ExpectTimeInSampleAfter(pitch.settling_5pct_s, T * std::log(20.0), 1e-3, "5 %");
}

// ---------------------------------------------------------------------------------------------
// Segments without a step

TEST(MetricsNoStep, UnchangedSetpointHasNoStepMetrics) {
  // Row 1 repeats row 0's attitude (only the speed changes): no axis has a step there.
  const std::vector<ScheduleRow> rows = {{0.0, 0.4, 0.0, 30.0, 0.0}, {5.0, 0.8, 0.0, 30.0, 0.0}};
  const double T = 0.5;
  const RunMetrics run = Record(rows, 10.0, 1e-3, [=](int segment, double t) {
    // Segment 1 carries on from segment 0's residual and gets a 1 deg excursion.
    const double t0 = segment == 0 ? t : t + 5.0;
    PitchSample p{-30.0 * kDegToRad * std::exp(-t0 / T)};
    if (segment == 1 && t >= 2.0 && t < 2.5) p.error_rad += 1.0 * kDegToRad;
    return p;
  });
  ASSERT_EQ(run.segments.size(), 2u);
  EXPECT_TRUE(run.segments[0].any_axis_defined);
  const SegmentMetrics& seg = run.segments[1];
  EXPECT_FALSE(seg.any_axis_defined);
  EXPECT_FALSE(seg.settling_2pct_s.has_value()) << "no step, not settled at 0";
  EXPECT_FALSE(seg.settling_5pct_s.has_value());
  EXPECT_DOUBLE_EQ(seg.max_overshoot_pct, 0.0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_FALSE(seg.axes[a].defined) << a;
    EXPECT_DOUBLE_EQ(seg.axes[a].step_deg, 0.0) << a;
    EXPECT_FALSE(seg.axes[a].settling_2pct_s.has_value()) << a;
    EXPECT_FALSE(seg.axes[a].rise_s.has_value()) << a;
    EXPECT_DOUBLE_EQ(seg.axes[a].overshoot_pct, 0.0) << a;
  }
  // The error integrals do not need a step: 1 deg over 0.5 s plus the residual of segment 0.
  const double residual = 30.0 * T * (std::exp(-5.0 / T) - std::exp(-10.0 / T));
  EXPECT_NEAR(seg.axes[1].iae_deg_s, 0.5 + residual, 1e-3 + 30.0 * std::exp(-5.0 / T) * 1e-3);
}

TEST(MetricsNoStep, RollNeverStepsInTable4) {
  // A perfect tracker on Table 4: roll (always 0) has no step in any segment, segment 0 (level
  // from level) none on any axis, and every axis that steps is settled at once.
  const auto rows = paper_table4_schedule();
  const RunMetrics run = Record(rows, 50.0, 1e-3, [](int, double) { return PitchSample{}; });
  ASSERT_EQ(run.segments.size(), rows.size());
  EXPECT_FALSE(run.segments[0].any_axis_defined);
  for (const SegmentMetrics& seg : run.segments) {
    EXPECT_FALSE(seg.axes[0].defined) << "segment " << seg.index;
    EXPECT_FALSE(seg.axes[0].settling_2pct_s.has_value()) << "segment " << seg.index;
    for (int a : {1, 2}) {
      if (!seg.axes[a].defined) continue;
      EXPECT_EQ(seg.axes[a].settling_2pct_s, std::optional<double>(0.0)) << seg.index << " " << a;
      EXPECT_DOUBLE_EQ(seg.axes[a].iae_deg_s, 0.0);
    }
    if (seg.index > 0) {
      EXPECT_TRUE(seg.any_axis_defined) << "segment " << seg.index;
    }
  }
}

}  // namespace
}  // namespace auvtune::engine
