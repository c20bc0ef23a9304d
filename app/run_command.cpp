// `auvtune run`: one scenario with one controller; the metrics table on stdout, the CSV, the
// JSON document and the MCAP recording (io/mcap_recording.hpp) on request. Exit 3 if the run
// diverged (what it had is written).
#include <cstdio>
#include <optional>

#include "commands.hpp"
#include "io/csv_writer.hpp"
#include "io/mcap_recording.hpp"
#include "io/metrics_tables.hpp"
#include "io/results_json.hpp"
#include "run_common.hpp"

namespace auvtune::app {
namespace {

int run(const Flags& f) {
  RunOptions o = load_options(f);
  long every = 1;
  if (auto e = f.get("--every")) every = static_cast<long>(whole_number("--every", *e, 1, 1000000));
  // The flag wins over the files and --set: it is the most specific thing the user typed.
  if (auto c = f.get("--controller"))
    o.load.sets.push_back("controller=\"" + controller_name("--controller", *c) + "\"");
  const engine::Config cfg = io::load_config(o.load);
  const std::optional<std::string> csv_path = f.get("--csv");
  std::optional<io::CsvWriter> csv;
  if (csv_path) {
    try {
      csv.emplace(*csv_path, cfg.plant);
    } catch (const std::exception& e) {
      throw UsageError(std::string("--csv: ") + e.what());
    }
  }
  // The recording: the same samples as the CSV (every --every-th), checked before the run.
  const std::optional<std::string> mcap_path = f.get("--mcap");
  io::RecordingOptions rec_options;
  if (auto c = f.get("--mcap-compression")) {
    if (!mcap_path) throw UsageError("--mcap-compression needs --mcap FILE");
    const auto parsed = io::mcap::parse_compression(*c);
    if (!parsed) throw UsageError("--mcap-compression " + *c + " is not known; valid: zstd, none");
    rec_options.compression = *parsed;
  }
  engine::Simulation sim(cfg);
  std::optional<io::RunRecording> mcap;
  if (mcap_path) {
    rec_options.mesh_obj = io::default_vehicle_mesh();
    try {
      mcap.emplace(*mcap_path, cfg, std::move(rec_options));
    } catch (const std::exception& e) {
      throw UsageError(std::string("--mcap: ") + e.what());
    }
  }
  long n = 0;
  const TimedRun t = timed_run(sim, [&](const engine::ControlSample& s) {
    if (n++ % every != 0) return;
    if (csv) csv->write(s);
    if (mcap) mcap->add(s, sim.controller().telemetry());
  });
  if (csv && !csv->close()) {
    std::fprintf(stderr, "error: writing %s failed\n", csv_path->c_str());
    return kExitFailure;
  }
  const engine::RunResult& r = t.result;
  if (mcap) {
    try {
      mcap->finish(r);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: writing %s failed: %s\n", mcap_path->c_str(), e.what());
      return kExitFailure;
    }
  }
  if (o.json) {
    io::Json out;
    out["config"] = io::to_json(cfg);
    out["metrics"] = io::to_json(r.metrics);
    out["engine"] = io::engine_report(r, t.wall_s, cfg);
    write_json_file(*o.json, out);
  }
  std::printf("# %s, %s controller: %ld steps in %.3f s wall (%.0fx real time)\n\n",
              cfg.scenario.name.c_str(), engine::to_string(cfg.controller), r.steps, t.wall_s,
              t.wall_s > 0 ? r.steps * cfg.physics.dt_s / t.wall_s : 0.0);
  const std::string plant = io::plant_summary_md(cfg.plant);
  if (!plant.empty()) std::printf("plant beyond the paper (PLANT.md):\n%s\n", plant.c_str());
  std::fputs(io::run_table_md(r.metrics).c_str(), stdout);
  const std::string plant_metrics =
      io::plant_metrics_md({engine::to_string(cfg.controller)}, {&r.metrics});
  if (!plant_metrics.empty()) std::printf("\n%s", plant_metrics.c_str());
  if (r.contact_steps > 0) {
    std::printf("\ncontact in %ld steps, max penetration %.2f mm\n", r.contact_steps,
                1e3 * r.max_penetration_m);
  }
  if (r.fault) {
    std::fprintf(stderr, "run stopped: %s; wrote the %ld samples before it\n", r.fault->c_str(),
                 r.samples);
    return kExitDiverged;
  }
  return kExitOk;
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Run one scenario with one controller and print its metrics");
  auto flags = std::make_shared<FlagSet>(cmd);
  add_load_flags(*flags);
  flags->value("--controller", "pid or adaptive (default: the config's)")
      .value("--csv", "write one row per control sample to FILE")
      .value("--every", "with --csv or --mcap, every N-th control sample (1 to 1000000)")
      .value("--mcap", "record the run as MCAP to FILE (the Foxglove channels, README)")
      .value("--mcap-compression", "with --mcap, the chunks' compression: zstd (default) or none");
  return {cmd, [flags] { return exit_code_of("error", [&] { return run(flags->collect()); }); }};
}

}  // namespace auvtune::app
