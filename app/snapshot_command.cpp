// `auvtune snapshot`: pictures of the scene at chosen times of a headless run, no display
// needed. Exit codes as for `auvtune run`: 0 ok, 2 bad input (nothing is written), 3 the run
// diverged (what it had is pictured), 1 anything else.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "picture_options.hpp"
#include "plot/font.hpp"
#include "report.hpp"

namespace auvtune::app {
namespace fs = std::filesystem;
using namespace auvtune::render;
namespace {

std::string time_tag(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%09.3f", t);
  return buf;
}


int snapshot(const Flags& f) {
  {
    const PictureOptions o = picture_options(f, true);
    const engine::Config cfg = io::load_config(o.load);
    std::vector<double> times = o.times_s;
    if (times.empty()) times.push_back(cfg.scenario.duration_s);
    for (double t : times)
      if (t < 0.0 || t > cfg.scenario.duration_s)
        throw UsageError("--t " + std::to_string(t) + " is outside the run; valid: [0, " +
                         std::to_string(cfg.scenario.duration_s) + "] s (scenario.duration)");
    check_out(*o.out);
    SceneSetup setup;
    setup.tank = cfg.tank;
    setup.vehicle = cfg.vehicle;
    SceneRenderer renderer(setup, o.width_px, o.height_px);  // before the run: fails fast
    // The scene is kept at the times asked for only: a run of any length fits in memory.
    CaptureOptions co;
    co.frame_times_s = times;
    const CapturedRun run = capture_run(cfg, co);
    for (double t : times) {
      if (run.fault && t > run_end_s(run)) {
        std::fprintf(stderr, "t = %g s: the run stopped at %g s (%s); no snapshot\n", t,
                     run_end_s(run), run.fault ? run.fault->c_str() : "");
        continue;
      }
      const fs::path file = *o.out / ("snapshot-" + std::string(to_string(o.camera)) + "-t" +
                                      time_tag(t) + ".png");
      write_png(file, renderer.render(frame_at(run, t), o.camera));
      std::printf("%s\n", file.c_str());
    }
    return run.fault ? kExitDiverged : kExitOk;
  }
}

}  // namespace

Command add_snapshot_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("snapshot", "Pictures of the scene at chosen times of a run (no display needed)");
  auto flags = std::make_shared<FlagSet>(cmd);
  add_picture_flags(*flags, true);
  return {cmd, [flags] { return exit_code_of("snapshot failed", [&] { return snapshot(flags->collect()); }); }};
}

}  // namespace auvtune::app
