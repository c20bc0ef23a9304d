#include "injection.hpp"

#include <cmath>
#include <numbers>

namespace auvtune::studies::analysis {
namespace {

struct Trace {
  std::vector<double> y;      // the axis's command at each sample
  std::vector<bool> clipped;  // some clipping at the sample
  std::string fault;
};

Trace run(Simulation& sim, const LoopState& op, int axis, long samples, double amplitude_Nm, double w_radps) {
  Trace t;
  t.y.reserve(samples);
  t.clipped.reserve(samples);
  sim.set_loop_state(op);
  const int ratio = sim.config().control_ratio();
  const double T_c = sim.config().control_period_s();
  const bool thrusters = sim.thrusters() != nullptr;  // (their achieved torque always lags)
  for (long k = 0; k < samples; ++k) {
    sim.set_torque_injection_B_Nm(amplitude_Nm * std::sin(w_radps * k * T_c) * Vec3::Unit(axis));
    for (int i = 0; i < ratio; ++i) {
      const engine::ControlSample* s = sim.step();
      if (s) {
        t.y.push_back(sim.torque_command_B_Nm()[axis]);
        t.clipped.push_back(s->saturated || (thrusters ? s->plant.at_limit_mask != 0
                                                       : s->plant.tau_achieved_B_Nm != s->plant.tau_demanded_B_Nm));
      }
      if (sim.fault()) {
        t.fault = *sim.fault();
        sim.set_torque_injection_B_Nm(Vec3::Zero());
        return t;
      }
    }
  }
  sim.set_torque_injection_B_Nm(Vec3::Zero());
  return t;
}

}  // namespace

InjectionResult inject(Simulation& sim, const LoopState& op, const InjectionSpec& spec) {
  const double T_c = sim.config().control_period_s();
  InjectionResult r;
  r.axis = spec.axis;
  // N samples spanning M whole periods: f = M / (N T_c).
  const double period_s = 1.0 / spec.frequency_hz;
  const int M = std::max(spec.periods, static_cast<int>(std::ceil(spec.min_measure_s / period_s)));
  const long N = std::max<long>(2, std::lround(M * period_s / T_c));
  r.frequency_hz = M / (N * T_c);
  const double w = 2.0 * std::numbers::pi * r.frequency_hz;
  const long S = std::lround(std::ceil(spec.settle_s / period_s) * period_s / T_c);  // whole periods
  const Trace base = run(sim, op, spec.axis, S + N, 0.0, w);
  const Trace with = run(sim, op, spec.axis, S + N, spec.amplitude_Nm, w);
  if (!with.fault.empty() || !base.fault.empty()) {
    r.fault = with.fault.empty() ? base.fault : with.fault;
    return r;
  }
  std::complex<double> Y = 0.0, U = 0.0;
  for (long k = S; k < S + N; ++k) {
    const double t = k * T_c;
    const std::complex<double> e = std::polar(1.0, -w * t);
    const double dy = with.y[k] - base.y[k];
    const double d = spec.amplitude_Nm * std::sin(w * t);
    Y += dy * e;
    U += (dy + d) * e;
    if (with.clipped[k] && !base.clipped[k]) r.saturated = true;
  }
  r.L = -Y / U;
  return r;
}

}  // namespace auvtune::studies::analysis
