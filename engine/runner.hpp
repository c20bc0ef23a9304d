// Runs a configuration to its end (or to a fault) and gathers the metrics. No clock, no I/O:
// callers time it and write files through the per-sample callback.
#pragma once

#include <functional>

#include "metrics.hpp"

namespace auvtune::engine {

struct RunResult {
  RunMetrics metrics;
  long steps = 0;
  long samples = 0;
  std::optional<std::string> fault;  // set when the run diverged
  double max_penetration_m = 0.0;
  long contact_steps = 0;
  long bullet_queries = 0;
  Vec6 theta_hat_final = Vec6::Zero();
  double restoring_hat_final_Nm = 0.0;  // the adaptive restoring term's estimate (z_b B)
};

using SampleSink = std::function<void(const ControlSample&)>;

RunResult run_to_end(Simulation& sim, const SampleSink& on_sample = {});
RunResult run_config(const Config& cfg, const SampleSink& on_sample = {});

}  // namespace auvtune::engine
