// `auvtune compare`: the scenario with both controllers, the metrics side by side and a verdict.
#include <cstdio>

#include "commands.hpp"
#include "io/metrics_tables.hpp"
#include "io/results_json.hpp"
#include "run_common.hpp"

namespace auvtune::app {
namespace {

int compare(const Flags& f) {
  const RunOptions o = load_options(f);
  const engine::Config base = io::load_config(o.load);
  engine::Config pid_cfg = base, ad_cfg = base;
  pid_cfg.controller = engine::ControllerKind::kPid;
  ad_cfg.controller = engine::ControllerKind::kAdaptive;
  const TimedRun pid = timed_run(pid_cfg, {});
  const TimedRun ad = timed_run(ad_cfg, {});
  const io::Comparison c = io::compare_tables(pid.result.metrics, ad.result.metrics);
  std::printf("# %s: intrinsic PID vs vehicle-fixed adaptive\n\n", base.scenario.name.c_str());
  const std::string plant = io::plant_summary_md(base.plant);
  if (!plant.empty()) std::printf("plant beyond the paper (PLANT.md):\n%s\n", plant.c_str());
  std::fputs(c.table_md.c_str(), stdout);
  const std::string plant_metrics =
      io::plant_metrics_md({"pid", "adaptive"}, {&pid.result.metrics, &ad.result.metrics});
  if (!plant_metrics.empty()) std::printf("\n%s", plant_metrics.c_str());
  std::printf("\nVerdict: %s.\n", c.verdict.c_str());
  bool diverged = false;
  for (const auto* t : {&pid, &ad}) {
    if (t->result.fault) {
      std::fprintf(stderr, "run stopped: %s\n", t->result.fault->c_str());
      diverged = true;
    }
  }
  if (o.json) {
    io::Json out;
    out["config"] = io::to_json(base);
    out["pid"] = {{"metrics", io::to_json(pid.result.metrics)},
                  {"engine", io::engine_report(pid.result, pid.wall_s, pid_cfg)}};
    out["adaptive"] = {{"metrics", io::to_json(ad.result.metrics)},
                       {"engine", io::engine_report(ad.result, ad.wall_s, ad_cfg)}};
    out["verdict"] = c.verdict;
    write_json_file(*o.json, out);
  }
  return diverged ? kExitDiverged : kExitOk;
}

}  // namespace

Command add_compare_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("compare", "Run the scenario with both controllers and compare their metrics");
  auto flags = std::make_shared<FlagSet>(cmd);
  add_load_flags(*flags);
  return {cmd, [flags] { return exit_code_of("error", [&] { return compare(flags->collect()); }); }};
}

}  // namespace auvtune::app
