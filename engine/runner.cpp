#include "runner.hpp"

namespace auvtune::engine {

RunResult run_to_end(Simulation& sim, const SampleSink& on_sample) {
  MetricsRecorder metrics(sim.schedule(), sim.config().scenario.duration_s,
                          sim.config().control_period_s());
  PlantMetricsRecorder plant(sim.config().plant, sim.config().scenario.duration_s,
                             sim.config().control_period_s());
  const bool plant_metrics = plant.active();
  RunResult r;
  while (!sim.done()) {
    if (const ControlSample* s = sim.step()) {
      metrics.add(*s);
      if (plant_metrics) plant.add(*s);
      if (on_sample) on_sample(*s);
      ++r.samples;
    }
  }
  r.metrics = metrics.finish();
  r.steps = sim.steps_done();
  r.fault = sim.fault();
  r.max_penetration_m = sim.max_penetration_m();
  r.contact_steps = sim.contact_steps();
  r.bullet_queries = sim.contacts() ? sim.contacts()->bullet_queries() : 0;
  r.theta_hat_final = sim.controller().telemetry().theta_hat;
  r.restoring_hat_final_Nm = sim.controller().telemetry().restoring_hat_Nm;
  r.metrics.plant = plant.finish();
  return r;
}

RunResult run_config(const Config& cfg, const SampleSink& on_sample) {
  Simulation sim(cfg);
  return run_to_end(sim, on_sample);
}

}  // namespace auvtune::engine
