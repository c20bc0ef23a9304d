// Linear analysis (issue 14) against closed forms: a PD on a double integrator, the paper PID's
// cubic at level trim as the control period shrinks, the Jacobian against the exact
// zero-order-hold discretisation of the same linear loop, the margins of loops whose margins
// are known analytically, a one-sample delay, the frequency response measured on the engine, a
// trim against a restoring moment, and bad operating points refused with the field named.
#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "simulation.hpp"
#include "studies/analysis/analysis.hpp"

namespace {

namespace an = auvtune::studies::analysis;
using namespace auvtune::engine;  // NOLINT: the test names the engine's types throughout
using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

Config paper(double rate_hz = 1000.0) {
  Config c;
  c.controller = ControllerKind::kPid;
  c.physics.dt_s = 1.0 / rate_hz;
  c.controllers.rate_hz = rate_hz;
  return c;
}

an::AnalysisResult analyze(const Config& c, bool simulate = false) {
  an::AnalysisSpec s;
  s.config = c;
  s.simulate = simulate;
  return an::analyze(s);
}

// The real roots of a monic cubic s^3 + a s^2 + b s + c with three real roots (trigonometric form).
std::vector<double> cubic_roots(double a, double b, double c) {
  const double p = b - a * a / 3.0, q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + c;
  const double r = 2.0 * std::sqrt(-p / 3.0);
  const double phi = std::acos(3.0 * q / (p * r)) / 3.0;
  std::vector<double> out;
  for (int k = 0; k < 3; ++k) out.push_back(r * std::cos(phi - 2.0 * kPi * k / 3.0) - a / 3.0);
  std::sort(out.begin(), out.end());
  return out;
}

// The real parts of the poles of one group (roll, pitch, yaw) whose dominant state is an
// angle, rate or integrator, sorted.
std::vector<double> axis_roots(const an::AnalysisResult& r, const std::string& group) {
  std::vector<double> out;
  for (const an::Pole& p : r.poles)
    if (p.group == group && p.s) out.push_back(p.s->real());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Analysis, PdOnADoubleIntegratorHasItsKnownRoots) {
  // No damping, no integral action: I theta'' = I (-k_p 2 theta - k_d theta'), s^2 + k_d s + 2 k_p.
  Config c = paper(1e5);
  c.vehicle.damping_linear_Nms.setZero();
  c.vehicle.damping_quadratic_Nms2.setZero();
  c.controllers.pid.ki.setZero();
  apply_vehicle_defaults(c);
  const an::AnalysisResult r = analyze(c);
  const char* axes[3] = {"roll", "pitch", "yaw"};
  for (int i = 0; i < 3; ++i) {
    const double kp = c.controllers.pid.kp[i], kd = c.controllers.pid.kd[i];
    const double disc = std::sqrt(kd * kd / 4.0 - 2.0 * kp);
    const std::vector<double> want = {-kd / 2.0 - disc, -kd / 2.0 + disc};
    std::vector<double> got = axis_roots(r, axes[i]);
    // The integrator states are still there (k_i = 0): a neutral root at 0 per axis.
    got.erase(std::remove_if(got.begin(), got.end(), [](double s) { return std::abs(s) < 1e-6; }), got.end());
    ASSERT_EQ(got.size(), 2u) << axes[i];
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(got[k], want[k], 1e-3 * std::abs(want[k])) << axes[i];
  }
}

TEST(Analysis, PaperPidRootsConvergeToTheCubicAsTheControlPeriodShrinks) {
  // MODEL.md: per axis s^3 + (k_d + b_i / I_i) s^2 + 2 k_p s + 2 k_i at level trim, at rest.
  const Config base = paper();
  const char* axes[3] = {"roll", "pitch", "yaw"};
  std::vector<std::vector<double>> want;
  for (int i = 0; i < 3; ++i) {
    const PidGains& g = base.controllers.pid;
    want.push_back(cubic_roots(g.kd[i] + base.vehicle.damping_linear_Nms[i] / base.vehicle.inertia_kgm2[i],
                               2.0 * g.kp[i], 2.0 * g.ki[i]));
  }
  // The printed figures (issue 14): roll (-32.45, -3.50, -0.176), pitch (-32.27, -3.52, -0.176),
  // yaw (-21.09, -4.13, -0.115).
  EXPECT_NEAR(want[0][0], -32.45, 0.005);
  EXPECT_NEAR(want[1][0], -32.27, 0.005);
  EXPECT_NEAR(want[2][0], -21.09, 0.005);
  std::vector<double> err;
  std::vector<std::vector<std::vector<double>>> got;
  for (double rate : {1e3, 1e4, 1e5}) {
    const an::AnalysisResult r = analyze(paper(rate));
    std::vector<std::vector<double>> per_axis;
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) {
      const std::vector<double> roots = axis_roots(r, axes[i]);
      ASSERT_EQ(roots.size(), 3u) << axes[i] << " at " << rate << " Hz";
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(roots[k] / want[i][k] - 1.0));
      per_axis.push_back(roots);
    }
    err.push_back(worst);
    got.push_back(per_axis);
  }
  // First order in T_c: ten times smaller per decade (the zero-order hold's half-sample lag).
  EXPECT_LT(err[0], 0.025);
  EXPECT_NEAR(err[0] / err[1], 10.0, 1.0);
  EXPECT_NEAR(err[1] / err[2], 10.0, 1.0);
  EXPECT_LT(err[2], 3e-4);
  // Richardson's extrapolation from 10 kHz and 100 kHz removes the first-order term: 1e-4.
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      const double extrapolated = (10.0 * got[2][i][k] - got[1][i][k]) / 9.0;
      EXPECT_NEAR(extrapolated / want[i][k], 1.0, 1e-4) << axes[i] << " root " << k;
    }
}

TEST(Analysis, JacobianEqualsTheExactDiscretisationOfTheLinearLoop) {
  // Per axis, linearised at level trim: delta' = w, I w' = tau - b w with tau held over T_c
  // (zero-order hold), tau_k = I (-k_p 2 delta_k - k_d w_k - k_i Omega_k) and Omega_k+1 = Omega_k +
  // T_c 2 delta_k (the forward Euler of (36)). The exact discretisation of the plant is
  // exp([[A, B], [0, 0]] T_c).
  const Config c = paper();
  an::AnalysisSpec s;
  s.config = c;
  s.simulate = false;
  const an::AnalysisResult r = an::analyze(s);
  const double T = c.control_period_s();
  const auto index = [&](const std::string& name) {
    for (size_t k = 0; k < r.loop.labels.size(); ++k)
      if (r.loop.labels[k].name == name) return static_cast<int>(k);
    ADD_FAILURE() << "no coordinate " << name;
    return 0;
  };
  const char* axes[3] = {"roll", "pitch", "yaw"};
  for (int i = 0; i < 3; ++i) {
    const double I = c.vehicle.inertia_kgm2[i], b = c.vehicle.damping_linear_Nms[i];
    const PidGains& g = c.controllers.pid;
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  // [delta, w, tau]
    M(0, 1) = 1.0;
    M(1, 1) = -b / I;
    M(1, 2) = 1.0 / I;
    const Eigen::Matrix3d E = (M * T).exp();
    const Eigen::Matrix2d Phi = E.topLeftCorner<2, 2>();
    const Eigen::Vector2d Gam = E.topRightCorner<2, 1>();
    const Eigen::RowVector3d K = I * Eigen::RowVector3d(-2.0 * g.kp[i], -g.kd[i], -g.ki[i]);
    Eigen::Matrix3d want = Eigen::Matrix3d::Zero();  // [delta, w, Omega]
    want.topLeftCorner<2, 2>() = Phi;
    want.topRows<2>() += Gam * K;
    want(2, 0) = 2.0 * T;
    want(2, 2) = 1.0;
    const std::string a = axes[i];
    const int id[3] = {index(a + " angle"), index(a + " rate"), index(a + " integrator")};
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col)
        EXPECT_NEAR(r.loop.A(id[row], id[col]), want(row, col), 3e-9)
            << a << " A(" << row << ", " << col << ")";
    // B: a torque added at the actuators enters as the plant's Gamma; C reads the command.
    for (int row = 0; row < 2; ++row) EXPECT_NEAR(r.loop.B(id[row], i), Gam[row], 1e-9) << a;
    for (int col = 0; col < 3; ++col) EXPECT_NEAR(r.loop.C(i, id[col]), K[col], 1e-6 * std::abs(K[col])) << a;
  }
}

TEST(Analysis, MarginsOfLoopsWithKnownMargins) {
  const std::vector<double> w = an::log_grid(1e-3, 1e3, 600);
  // k / (s (s + 1)) with k = 1: |L| = 1 at w_c^2 = (sqrt 5 - 1) / 2, PM = 90 - atan(w_c) deg,
  // no phase crossover (GM infinite), delay margin PM / w_c.
  const an::LoopResponse L = [](double x) { return 1.0 / (cd(0, x) * (cd(0, x) + 1.0)); };
  const an::Margins m = an::margins_of(L, w);
  const double wc = std::sqrt((std::sqrt(5.0) - 1.0) / 2.0);
  const double pm = 90.0 - std::atan(wc) * 180.0 / kPi;
  ASSERT_TRUE(m.phase_margin_deg && m.crossover_w_radps && m.delay_margin_s);
  EXPECT_NEAR(*m.crossover_w_radps, wc, 1e-9);
  EXPECT_NEAR(*m.phase_margin_deg, pm, 1e-7);
  EXPECT_NEAR(*m.delay_margin_s, pm * kPi / 180.0 / wc, 1e-8);
  EXPECT_FALSE(m.gain_margin_db.has_value());
  // With a delay tau: the phase crossover solves atan(w) + tau w = pi / 2 (bisection here), and
  // GM = w_p sqrt(1 + w_p^2).
  const double tau = 0.5;
  double lo = 0.01, hi = 10.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::atan(mid) + tau * mid < kPi / 2.0 ? lo : hi) = mid;
  }
  const double wp = 0.5 * (lo + hi);
  const an::LoopResponse Ld = [&](double x) { return std::polar(1.0, -tau * x) * L(x); };
  const an::Margins md = an::margins_of(Ld, w);
  ASSERT_TRUE(md.gain_margin_db && md.gain_margin_w_radps);
  EXPECT_NEAR(*md.gain_margin_w_radps, wp, 1e-8);
  EXPECT_NEAR(*md.gain_margin_db, 20.0 * std::log10(wp * std::sqrt(1.0 + wp * wp)), 1e-7);
  // Disk margins (Seiler, Packard, Gahinet 2020, skew 0): L = 1/s has |S - T| = 1 at every w,
  // alpha = 2, any gain increase and a disk phase margin of 90 deg.
  const an::Margins mi = an::margins_of([](double x) { return 1.0 / cd(0, x); }, w);
  EXPECT_NEAR(mi.disk_alpha, 2.0, 1e-9);
  EXPECT_NEAR(mi.disk_phase_margin_deg, 90.0, 1e-7);
  EXPECT_NEAR(*mi.phase_margin_deg, 90.0, 1e-7);
  // A static L = 1/2: |(1 - L)/(1 + L)| = 1/3, alpha = 6, disk phase margin 2 atan 3.
  const an::Margins ms = an::margins_of([](double) { return cd(0.5, 0.0); }, w);
  EXPECT_NEAR(ms.disk_alpha, 6.0, 1e-12);
  EXPECT_NEAR(ms.disk_phase_margin_deg, 2.0 * std::atan(3.0) * 180.0 / kPi, 1e-9);
  EXPECT_FALSE(ms.disk_gain_margin_db.has_value());
  // alpha = 1 from |S - T| = 2: L = 1/3 gives (2/3)/(4/3) = 1/2, alpha 4; L = -1/3 gives
  // (4/3)/(2/3) = 2: alpha 1, disk GM (2 + 1)/(2 - 1) = 3 (9.54 dB).
  const an::Margins mn = an::margins_of([](double) { return cd(-1.0 / 3.0, 0.0); }, w);
  EXPECT_NEAR(mn.disk_alpha, 1.0, 1e-12);
  EXPECT_NEAR(*mn.disk_gain_margin_db, 20.0 * std::log10(3.0), 1e-9);
}

TEST(Analysis, OneSampleDelayTakesOmegaTcOffThePhase) {
  Config c0 = paper();
  Config c1 = c0;
  c1.plant.sensors.enabled = true;
  c1.plant.sensors.delay_samples = 1;
  const an::AnalysisResult r0 = analyze(c0), r1 = analyze(c1);
  const double T = c0.control_period_s();
  for (int i = 0; i < 3; ++i) {
    const an::LoopResponse L0 = an::axis_loop(r0.loop, i), L1 = an::axis_loop(r1.loop, i);
    for (double w : {0.1, 1.0, 10.0, 100.0, 1000.0}) {
      const cd ratio = L1(w) / L0(w);
      EXPECT_NEAR(std::abs(ratio), 1.0, 1e-7) << "axis " << i << " at " << w;
      EXPECT_NEAR(std::arg(ratio), -w * T, 1e-7) << "axis " << i << " at " << w;
    }
    // And the delay margin shrinks by about one sample.
    EXPECT_NEAR(*r0.axes[i].margins.delay_margin_s - *r1.axes[i].margins.delay_margin_s, T, 0.2 * T);
  }
}

TEST(Analysis, FrequencyResponseOnTheEngineMatchesTheLinearOneAtSmallAmplitude) {
  const an::AnalysisResult r = analyze(paper(), true);
  ASSERT_EQ(r.simulated.size(), 15u);
  for (const an::SimulatedPoint& p : r.simulated) {
    EXPECT_TRUE(p.agrees) << p.axis << " at " << p.frequency_hz << " Hz: " << p.note;
    EXPECT_NEAR(p.magnitude_db, p.linear_magnitude_db, 0.05) << p.axis << " at " << p.frequency_hz;
    EXPECT_NEAR(p.phase_deg, p.linear_phase_deg, 0.5) << p.axis << " at " << p.frequency_hz;
  }
  // At an amplitude that saturates (the box is +-50 N m), the engine's response leaves the
  // linear one and the point says why.
  an::AnalysisSpec s;
  s.config = paper();
  s.sim_frequencies_hz = {0.5};
  s.sim_amplitude_Nm = 50.0;
  s.config.controllers.torque_limit_Nm = 50.0;
  s.config.controllers.pid.kp *= 3.0;
  const an::AnalysisResult big = an::analyze(s);
  bool some_saturated = false;
  for (const an::SimulatedPoint& p : big.simulated)
    some_saturated = some_saturated || p.note.find("saturation") != std::string::npos;
  EXPECT_TRUE(some_saturated);
}

TEST(Analysis, LoopStateRoundTripReproducesTheStepBitForBit) {
  // The map the Jacobian differentiates is Simulation::step itself: a second simulation set to
  // the first one's LoopState takes the same steps to the bit, on the paper plant and on one with
  // thrusters (lag), a sensor delay, hydrostatics and added mass.
  for (bool realistic : {false, true}) {
    Config c = paper();
    c.controller = realistic ? ControllerKind::kAdaptive : ControllerKind::kPid;
    if (realistic) {
      c.plant.hydrostatics.enabled = true;
      c.plant.added_mass.enabled = true;
      c.plant.sensors.enabled = true;
      c.plant.sensors.delay_samples = 3;
      c.plant.actuators.model = ActuatorModel::kThrusters;
      for (Thruster& t : c.plant.actuators.thrusters) t.time_constant_s = 0.05;
    }
    Simulation a(c), b(c);
    for (int k = 0; k < 3100; ++k) a.step();  // into the first step of Table 4
    b.set_loop_state(a.loop_state());
    for (int k = 0; k < 500; ++k) {
      a.step();
      b.step();
    }
    const RigidBodyState& x = a.state();
    const RigidBodyState& y = b.state();
    EXPECT_EQ(x.q_NB.coeffs(), y.q_NB.coeffs()) << realistic;
    EXPECT_EQ(x.w_B_radps, y.w_B_radps) << realistic;
    EXPECT_EQ(x.v_B_mps, y.v_B_mps) << realistic;
    EXPECT_EQ(a.loop_state().controller, b.loop_state().controller) << realistic;
  }
}

TEST(Analysis, TrimAgainstARestoringMomentUsesTheIntegrator) {
  // A 2 cm metacentric height at 10 deg of pitch: the PID's integrator holds the moment at the
  // trim, the command cancels r_B x f_B, and the trim is an equilibrium at the asked attitude.
  Config c = paper();
  c.plant.hydrostatics.enabled = true;
  an::AnalysisSpec s;
  s.config = c;
  s.simulate = false;
  s.op.attitude_deg = Vec3(0.0, 10.0, 0.0);
  const an::AnalysisResult r = an::analyze(s);
  EXPECT_TRUE(r.op.equilibrium) << r.op.residual;
  EXPECT_NEAR(r.op.attitude_deg.y(), 10.0, 1e-9);
  const double B = c.plant.hydrostatics.buoyancy_N, zb = -c.plant.hydrostatics.r_B_m.z();
  // The pendulum moment about y at pitch theta is -z_b B sin(theta); the command is its opposite.
  EXPECT_NEAR(r.loop.command_B_Nm.y(), zb * B * std::sin(10.0 * kPi / 180.0), 1e-9);
  // Without integral action the attitude cannot be held: the trim settles elsewhere and says so.
  s.config.controllers.pid.ki.setZero();
  const an::AnalysisResult p = an::analyze(s);
  EXPECT_TRUE(p.op.equilibrium);
  // There the PD's moment I k_p eta, eta = 2 sin(10 deg - theta), balances z_b B sin(theta).
  const double theta = p.op.attitude_deg.y() * kPi / 180.0;
  EXPECT_NEAR(c.vehicle.inertia_kgm2.y() * c.controllers.pid.kp.y() * 2.0 * std::sin(10.0 * kPi / 180.0 - theta),
              zb * B * std::sin(theta), 1e-9);
  EXPECT_LT(p.op.attitude_deg.y(), 10.0);
  bool noted = false;
  for (const std::string& n : p.op.notes) noted = noted || n.find("cannot hold") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(Analysis, BadOperatingPointsAndFrequenciesAreRefusedWithTheFieldNamed) {
  const auto refused = [](an::AnalysisSpec s, const std::string& field) {
    try {
      an::analyze(s);
      ADD_FAILURE() << field << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  an::AnalysisSpec s;
  s.config = paper();
  s.simulate = false;
  an::AnalysisSpec t = s;
  t.op.at_s = 51.0;  // past the 50 s scenario
  refused(t, "--at");
  t = s;
  t.op.at_s = -1.0;
  refused(t, "--at");
  t = s;
  t.op.at_s = 1.0;
  t.op.attitude_deg = Vec3::Zero();
  refused(t, "--at");
  t = s;
  t.op.attitude_deg = Vec3(0.0, 90.0, 0.0);
  refused(t, "--attitude-deg");
  t = s;
  t.op.attitude_deg = Vec3(std::nan(""), 0.0, 0.0);
  refused(t, "--attitude-deg");
  t = s;
  t.op.speed_mps = 9.0;
  refused(t, "--speed");
  t = s;
  t.sim_frequencies_hz = {500.0};  // the Nyquist frequency of 1 kHz
  refused(t, "--fr-hz");
  t = s;
  t.sim_frequencies_hz = {-1.0};
  refused(t, "--fr-hz");
  t = s;
  t.sim_amplitude_Nm = 0.0;
  refused(t, "--fr-amplitude");
}

}  // namespace
