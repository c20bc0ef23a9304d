// Engine throughput. The figure of record is BM_PaperRun/pid/contacts: the paper's 50 s
// Table 4 run at 1 ms (50,000 steps) with contact detection on. BM_BareRk4Loop is the floor:
// the same equations and controller with no collision, no schedule lookup and no metrics.
#include <benchmark/benchmark.h>

#include <cmath>

#include "io/config_json.hpp"
#include "pid_controller.hpp"
#include "runner.hpp"

namespace {
using namespace auvtune::engine;
namespace io = auvtune::io;

Config scenario(const char* name, ControllerKind kind, bool contacts) {
  io::LoadRequest req{std::string(AUVTUNE_SOURCE_DIR) + "/config", name, {}};
  Config c = io::load_config(req);
  c.controller = kind;
  c.physics.contacts = contacts;
  return c;
}

void run_bench(benchmark::State& state, const Config& cfg) {
  long steps = 0;
  for (auto _ : state) {
    Simulation sim(cfg);
    const RunResult r = run_to_end(sim);
    benchmark::DoNotOptimize(r.metrics.geodesic_iae_deg_s);
    steps += r.steps;
  }
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["realtime_x"] =
      benchmark::Counter(steps * cfg.physics.dt_s, benchmark::Counter::kIsRate);
}

void BM_PaperRun_PidContacts(benchmark::State& s) {
  run_bench(s, scenario("paper-table4", ControllerKind::kPid, true));
}
void BM_PaperRun_PidNoContacts(benchmark::State& s) {
  run_bench(s, scenario("paper-table4", ControllerKind::kPid, false));
}
void BM_PaperRun_AdaptiveContacts(benchmark::State& s) {
  run_bench(s, scenario("paper-table4", ControllerKind::kAdaptive, true));
}
// Pressed against the walls for most of the run: every step goes through Bullet.
void BM_TankBump_PidContacts(benchmark::State& s) {
  run_bench(s, scenario("tank-bump", ControllerKind::kPid, true));
}

// Issue 12: every part of PLANT.md on (pool-realistic: hydrostatics, added mass, current, sensor
// noise and delay, the six thrusters) plus a random disturbance torque and a wave, so that each
// model's cost is in the figure. Compare with BM_PaperRun_PidContacts in the same run.
void BM_PoolRealistic(benchmark::State& s) {
  Config c = scenario("pool-realistic", ControllerKind::kPid, true);
  c.plant.disturbance.random.sigma = 0.2;
  c.plant.disturbance.wave.push_back({1, 0.5, 0.2, 0.0});
  run_bench(s, c);
}
void BM_PoolRealistic_Adaptive(benchmark::State& s) {
  Config c = scenario("pool-realistic", ControllerKind::kAdaptive, true);
  c.controllers.adaptive.restoring_term = true;
  run_bench(s, c);
}

// Out of line so that callgrind can count it alone (--toggle-collect='*bare_rk4_run*').
__attribute__((noinline)) RigidBodyState bare_rk4_run(const Config& cfg) {
  const double dt = cfg.physics.dt_s;
  IntrinsicPid pid(cfg.controllers.pid, cfg.controllers.torque_limit_Nm);
  RigidBodyState x = initial_state(cfg.scenario);
  AttitudeSetpoint sp;
  BodyWrench u;
  for (long k = 0; k < 50000; ++k) {
    if (k == 5000) sp.q_ND = quat_from_euler_zyx(0.0, -0.349, 0.349);
    u.tau_B_Nm = pid.update(x, sp, dt);
    u.f_B_N = surge_force_B(cfg.vehicle, 0.4, x.v_B_mps.x());
    x = rk4_step(cfg.vehicle, x, u, nullptr, cfg.tank.contact, dt);
  }
  return x;
}

void BM_BareRk4Loop(benchmark::State& state) {
  const Config cfg = scenario("paper-table4", ControllerKind::kPid, false);
  for (auto _ : state) benchmark::DoNotOptimize(bare_rk4_run(cfg));
}

// The arithmetic floor of issue 17: mirrors the loop of ../shared/bench/floor.cpp (keep the two in
// step when either changes). The same operations in the same order: the desired rotation from
// the Table 4 row by three axis-angle factors every step, the intrinsic PID with Table 3's inertia
// as its estimate and a 50 N m clip, the surge force, and RK4 at 1 ms on (q, w, v, p) with the
// stage rotations through a normalised quaternion; no collision, schedule object, metrics or
// sampling. Fixed-size Eigen throughout. Returns q_w + 1e-9 p_x, the file's check value.
__attribute__((noinline)) double floor_run() {
  using V3 = Eigen::Vector3d;
  using M3 = Eigen::Matrix3d;
  using Q = Eigen::Quaterniond;
  const V3 inertia(0.2568, 0.3841, 0.3716), quad(0.29, 0.531, 0.345), lin(0.291, 0.373, 0.125);
  const V3 drag_l(5, 10, 10), drag_q(20, 40, 40);
  const double mass = 16.0;
  const V3 kp(60, 60, 45), kd(35, 35, 25), ki(10, 10, 5);
  // Table 4 rows (roll, pitch, yaw) in degrees, 5 s each.
  static constexpr double rows_deg[10][3] = {{0, 0, 0},   {0, -20, 20}, {0, -40, 30}, {0, -10, 10},
                                             {0, 10, -5}, {0, 45, -20}, {0, 60, -35}, {0, 50, -25},
                                             {0, 35, -15}, {0, 20, 0}};
  auto rate_dot = [&](const V3& w, const V3& tau) {
    const V3 damp = -(quad.cwiseProduct(w.cwiseAbs()).cwiseProduct(w) + lin.cwiseProduct(w));
    return V3((tau + damp - w.cross(inertia.cwiseProduct(w))).cwiseQuotient(inertia));
  };
  auto vel_dot = [&](const V3& v, const V3& w, const V3& f) {
    return V3((f - drag_l.cwiseProduct(v) - drag_q.cwiseProduct(v.cwiseAbs()).cwiseProduct(v)) /
                  mass -
              w.cross(v));
  };
  auto att_dot = [](const Q& q, const V3& w) {
    Q out = q * Q(0, w.x(), w.y(), w.z());
    out.coeffs() *= 0.5;
    return out;
  };
  auto q_plus = [](const Q& a, const Q& b, double h) {
    Q out;
    out.coeffs() = a.coeffs() + h * b.coeffs();
    return out;
  };
  const double dt = 1e-3, deg = M_PI / 180;
  Q q = Q::Identity();
  V3 w = V3::Zero(), omega_i = V3::Zero(), v = V3::Zero(), p(-12, 0, 0);
  for (int k = 0; k < 50000; ++k) {
    const double* row = rows_deg[k / 5000];
    const M3 R_d = (Eigen::AngleAxisd(row[2] * deg, V3::UnitZ()) *
                    Eigen::AngleAxisd(row[1] * deg, V3::UnitY()) *
                    Eigen::AngleAxisd(row[0] * deg, V3::UnitX()))
                       .toRotationMatrix();
    const M3 E = R_d.transpose() * q.toRotationMatrix();
    const M3 skew = E - E.transpose();
    const V3 eta(skew(2, 1), skew(0, 2), skew(1, 0));
    const V3 cross_term =
        inertia.cwiseProduct(omega_i).cross(w) + inertia.cwiseProduct(w).cross(omega_i);
    const V3 omega_i_dot = -0.5 * (w.cross(omega_i) - cross_term.cwiseQuotient(inertia)) + eta;
    const V3 tau = inertia.cwiseProduct(-kp.cwiseProduct(eta) - kd.cwiseProduct(w) -
                                        ki.cwiseProduct(omega_i))
                       .cwiseMax(-50)
                       .cwiseMin(50);
    omega_i += dt * omega_i_dot;
    const V3 f(5 * 0.4 + 20 * 0.16 + 40 * (0.4 - v.x()), 0, 0);

    const Q q1 = att_dot(q, w);
    const V3 w1 = rate_dot(w, tau), v1 = vel_dot(v, w, f), p1 = q * v;
    const Q qa = q_plus(q, q1, dt / 2);
    const V3 wa = w + dt / 2 * w1, va = v + dt / 2 * v1;
    const Q q2 = att_dot(qa, wa);
    const V3 w2 = rate_dot(wa, tau), v2 = vel_dot(va, wa, f), p2 = qa.normalized() * va;
    const Q qb = q_plus(q, q2, dt / 2);
    const V3 wb = w + dt / 2 * w2, vb = v + dt / 2 * v2;
    const Q q3 = att_dot(qb, wb);
    const V3 w3 = rate_dot(wb, tau), v3 = vel_dot(vb, wb, f), p3 = qb.normalized() * vb;
    const Q qc = q_plus(q, q3, dt);
    const V3 wc = w + dt * w3, vc = v + dt * v3;
    const Q q4 = att_dot(qc, wc);
    const V3 w4 = rate_dot(wc, tau), v4 = vel_dot(vc, wc, f), p4 = qc.normalized() * vc;
    q.coeffs() += dt / 6 * (q1.coeffs() + 2 * q2.coeffs() + 2 * q3.coeffs() + q4.coeffs());
    q.normalize();
    w += dt / 6 * (w1 + 2 * w2 + 2 * w3 + w4);
    v += dt / 6 * (v1 + 2 * v2 + 2 * v3 + v4);
    p += dt / 6 * (p1 + 2 * p2 + 2 * p3 + p4);
  }
  return q.w() + 1e-9 * p.x();
}

void BM_Floor(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(floor_run());
  state.counters["realtime_x"] = benchmark::Counter(50.0, benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_Floor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRun_PidContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRun_PidNoContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRun_AdaptiveContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TankBump_PidContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoolRealistic)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoolRealistic_Adaptive)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BareRk4Loop)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
