// Engine throughput. The figure of record is BM_PaperRun/pid/contacts: the paper's 50 s
// Table 4 run at 1 ms (50,000 steps) with contact detection on. BM_BareRk4Loop is the floor:
// the same equations and controller with no collision, no schedule lookup and no metrics.
#include <benchmark/benchmark.h>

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

void BM_BareRk4Loop(benchmark::State& state) {
  const Config cfg = scenario("paper-table4", ControllerKind::kPid, false);
  const double dt = cfg.physics.dt_s;
  for (auto _ : state) {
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
    benchmark::DoNotOptimize(x);
  }
}

BENCHMARK(BM_PaperRun_PidContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRun_PidNoContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRun_AdaptiveContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TankBump_PidContacts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoolRealistic)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoolRealistic_Adaptive)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BareRk4Loop)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
