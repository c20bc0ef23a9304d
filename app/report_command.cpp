#include "report_command.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <tuple>

#include "cli_errors.hpp"
#include "io/atomic_file.hpp"
#include "io/config_json.hpp"
#include "plot/font.hpp"
#include "report.hpp"

namespace auvtune::render {
namespace fs = std::filesystem;
namespace {

using cli::exit_code_of;
using cli::kExitDiverged;
using cli::kExitOk;
using cli::UsageError;

struct Options {
  io::LoadRequest load;
  std::optional<std::string> controller;        // snapshot
  std::vector<std::string> controllers;         // report
  std::vector<double> times_s;
  CameraPreset camera = CameraPreset::kIso;
  int width_px = 1280, height_px = 720;
  std::optional<fs::path> out;
};

double parse_time(const std::string& v) {
  char* end = nullptr;
  const double t = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !std::isfinite(t))
    throw UsageError("--t " + v + " is not a finite number of seconds");
  return t;
}

Options parse(const std::vector<std::string>& args, bool snapshot) {
  Options o;
  o.load.config_dir = io::default_config_dir();
  o.controllers = {"pid", "adaptive"};
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
      return args[++i];
    };
    if (a == "--scenario") o.load.scenario = value();
    else if (a == "--set") o.load.sets.push_back(value());
    else if (a == "--config-dir") o.load.config_dir = value();
    else if (a == "--out") o.out = value();
    else if (a == "--camera") {
      const std::string c = value();
      const auto cam = parse_camera(c);
      if (!cam) throw UsageError("--camera " + c + " is not a camera; valid: iso, side, top, chase");
      o.camera = *cam;
    } else if (snapshot && a == "--controller") {
      const std::string c = value();
      if (c != "pid" && c != "adaptive")
        throw UsageError("--controller " + c + " is not a controller; valid: pid, adaptive");
      o.controller = c;
    } else if (!snapshot && a == "--controllers") {
      o.controllers.clear();
      const std::string list = value();
      size_t start = 0;
      while (start <= list.size()) {
        const size_t comma = std::min(list.find(',', start), list.size());
        const std::string c = list.substr(start, comma - start);
        if (c != "pid" && c != "adaptive")
          throw UsageError("--controllers " + list + ": '" + c +
                           "' is not a controller; valid: pid, adaptive, or pid,adaptive");
        if (std::find(o.controllers.begin(), o.controllers.end(), c) != o.controllers.end())
          throw UsageError("--controllers " + list + " names " + c + " twice");
        o.controllers.push_back(c);
        start = comma + 1;
      }
    } else if (snapshot && a == "--t") {
      o.times_s.push_back(parse_time(value()));
    } else if (snapshot && a == "--size") {
      try {
        std::tie(o.width_px, o.height_px) = parse_size("--size", value());
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    } else {
      throw UsageError("unknown option '" + a + "'");
    }
  }
  if (!o.out) throw UsageError(std::string(snapshot ? "snapshot" : "report") + " needs --out DIR");
  if (snapshot && o.controller) o.load.sets.push_back("controller=\"" + *o.controller + "\"");
  return o;
}

// The output folder must be makeable before anything runs: a bad --out costs no simulation.
void check_out(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw UsageError("--out " + dir.string() + " cannot be created: " +
                     (ec ? ec.message() : std::string("not a directory")));
  // A folder that exists may still refuse files (read-only, /proc): try one.
  const fs::path probe = dir / ".auvtune-write-test";
  if (!std::ofstream(probe)) throw UsageError("--out " + dir.string() + " is not writable");
  fs::remove(probe, ec);
}

std::string time_tag(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%09.3f", t);
  return buf;
}

}  // namespace

void print_render_usage() {
  std::fputs(
      "  auvtune snapshot --scenario NAME|FILE [--controller pid|adaptive] [--t SECONDS]...\n"
      "                   [--camera iso|side|top|chase] [--size WxH] [--set PATH=JSON]... --out DIR\n"
      "  auvtune report --scenario NAME|FILE [--controllers pid,adaptive] [--camera C]\n"
      "                 [--set PATH=JSON]... --out DIR\n",
      stderr);
}

int snapshot_command(const std::vector<std::string>& args) {
  return exit_code_of("snapshot failed", [&] {
    const Options o = parse(args, true);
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
  });
}

int report_command(const std::vector<std::string>& args) {
  return exit_code_of("report failed", [&] {
    const auto t0 = std::chrono::steady_clock::now();
    const Options o = parse(args, false);
    const engine::Config base = io::load_config(o.load);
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
    const Report rep = build_report(runs, ro);
    write_report_dir(rep, *o.out);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("report: %s (%zu figures, %zu snapshots) in %.2f s\n",
                (*o.out / "index.html").c_str(), rep.figures.size(), rep.snapshots.size(), wall_s);
    bool diverged = false;
    for (const auto& r : runs) diverged = diverged || r.fault.has_value();
    return diverged ? kExitDiverged : kExitOk;
  });
}

}  // namespace auvtune::render
