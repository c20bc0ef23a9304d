// `auvtune report`: the paper's figures, scene snapshots at each setpoint change, the metrics
// table and the config of one or both controllers' runs, as a folder (index.html, report.md,
// PNGs). Exit codes as for `auvtune run`.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "commands.hpp"
#include "picture_options.hpp"
#include "plot/font.hpp"
#include "report.hpp"
#include "analysis_figures.hpp"
#include "tune_section.hpp"

namespace auvtune::app {
namespace fs = std::filesystem;
using namespace auvtune::render;
namespace {

int report(const Flags& f) {
  {
    const auto t0 = std::chrono::steady_clock::now();
    const PictureOptions o = picture_options(f, false);
    const engine::Config base = io::load_config(o.load);
    // Read before --out is made and before the runs: a folder that is not a tune's leaves no
    // empty report folder and costs no simulation.
    std::optional<TuneFolder> tune;
    if (auto dir = f.get("--tune")) tune = read_tune_folder(*dir, "--tune");
    check_out(*o.out);
    Font{kDefaultFontPath};  // a missing font fails before the runs, not after
    std::vector<CapturedRun> runs;
    for (const auto& c : o.controllers) {
      engine::Config cfg = base;
      cfg.controller = c == "pid" ? engine::ControllerKind::kPid : engine::ControllerKind::kAdaptive;
      runs.push_back(capture_run(cfg));
    }
    ReportOptions ro;
    ro.camera = o.camera;
    Report rep = build_report(runs, ro);
    // The linear analysis of each controller at the end of its run (issue 14).
    for (const auto& c : o.controllers) {
      engine::Config cfg = base;
      cfg.controller = c == "pid" ? engine::ControllerKind::kPid : engine::ControllerKind::kAdaptive;
      rep.figure_sections.push_back(build_analysis_section(report_analysis(cfg)));
    }
    if (tune) rep.figure_sections.push_back(build_tune_section(*tune));
    write_report_dir(rep, *o.out);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const size_t tune_figures = tune ? rep.figure_sections.back().figures.size() : 0;
    std::printf("report: %s (%zu figures, %zu snapshots%s) in %.2f s\n",
                (*o.out / "index.html").c_str(), rep.figures.size(), rep.snapshots.size(),
                tune ? (", " + std::to_string(tune_figures) + " tuning figures" +
                        (tune->finished ? "" : ", tune unfinished"))
                           .c_str()
                     : "",
                wall_s);
    bool diverged = false;
    for (const auto& r : runs) diverged = diverged || r.fault.has_value();
    return diverged ? kExitDiverged : kExitOk;
  }
}


}  // namespace

Command add_report_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "A report of one or both controllers' runs: figures, snapshots, metrics");
  auto flags = std::make_shared<FlagSet>(cmd);
  add_picture_flags(*flags, false);
  flags->value("--tune", "a tune's --out folder: adds its convergence, Pareto front and best gains");
  return {cmd, [flags] { return exit_code_of("report failed", [&] { return report(flags->collect()); }); }};
}

}  // namespace auvtune::app
