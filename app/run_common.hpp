// What `auvtune run` and `auvtune compare` share: the flags that load a config, the timed run,
// and the --json document.
#pragma once

#include <optional>
#include <string>

#include "cli.hpp"
#include "io/config_json.hpp"
#include "runner.hpp"

namespace auvtune::app {

struct RunOptions {
  io::LoadRequest load{"", "paper-table4", {}};  // config_dir: load_options sets it
  std::optional<std::string> json;
};

// --scenario, --set (repeatable), --config-dir, --json.
void add_load_flags(FlagSet& flags);
// Reads them (the controller flag, if any, is appended to the --set list by the caller), and
// refuses a --json that cannot be written before anything runs, without creating it.
RunOptions load_options(const Flags& f);

struct TimedRun {
  engine::RunResult result;
  double wall_s;  // the simulation loop alone (engine.wall_s)
};
TimedRun timed_run(const engine::Config& cfg, const engine::SampleSink& sink);
// The same for a simulation the caller holds (its sink reads the controller's telemetry).
TimedRun timed_run(engine::Simulation& sim, const engine::SampleSink& sink);

// Written whole or not at all (a temporary file renamed over the target).
void write_json_file(const std::string& path, const io::Json& j);

}  // namespace auvtune::app
