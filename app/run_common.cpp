#include "run_common.hpp"

#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "io/atomic_file.hpp"

namespace auvtune::app {
namespace fs = std::filesystem;

void add_load_flags(FlagSet& flags) {
  flags.value("--scenario", "scenario name (config/scenarios/NAME.json) or a file")
      .list("--set", "PATH=JSON: override one config value, e.g. controllers.pid.kp=[60,60,45]")
      .value("--config-dir", "the config folder (default: $AUVTUNE_CONFIG_DIR, else the installed one)")
      .value("--json", "write config, metrics and engine report as JSON to FILE");
}

RunOptions load_options(const Flags& f) {
  RunOptions o;
  if (auto s = f.get("--scenario")) o.load.scenario = *s;
  o.load.config_dir = config_dir_of(f);
  o.load.sets = f.all("--set");
  o.json = f.get("--json");
  if (o.json) {
    // Checked, not created: a refused run must leave no empty file behind.
    const fs::path p(*o.json);
    const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    std::error_code ec;
    const bool ok = fs::is_directory(p, ec) ? false
                    : fs::exists(p, ec)     ? ::access(p.c_str(), W_OK) == 0
                                            : ::access(dir.c_str(), W_OK) == 0;
    if (!ok) throw UsageError("--json " + *o.json + " cannot be written");
  }
  return o;
}

TimedRun timed_run(const engine::Config& cfg, const engine::SampleSink& sink) {
  engine::Simulation sim(cfg);
  return timed_run(sim, sink);
}

TimedRun timed_run(engine::Simulation& sim, const engine::SampleSink& sink) {
  const auto t0 = std::chrono::steady_clock::now();
  engine::RunResult r = engine::run_to_end(sim, sink);
  const auto t1 = std::chrono::steady_clock::now();
  return {std::move(r), std::chrono::duration<double>(t1 - t0).count()};
}

void write_json_file(const std::string& path, const io::Json& j) {
  io::write_file_atomic(path, j.dump(2) + "\n");
}

}  // namespace auvtune::app
