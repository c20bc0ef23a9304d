// `auvtune analyze` (issue 14): the linear analysis of the closed loop at an operating point,
// a table on the terminal, every number with --json, the figures with --out.
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "commands.hpp"
#include "image.hpp"
#include "report/analysis_figures.hpp"
#include "run_common.hpp"
#include "studies/analysis/analysis.hpp"

namespace auvtune::app {
namespace {
namespace fs = std::filesystem;
namespace an = studies::analysis;

// "a,b,c" of numbers in [lo, hi], each read by number() so the message names the flag.
std::vector<double> number_list(const std::string& flag, const std::string& text, double lo, double hi,
                                size_t count = 0) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(number(flag, item, lo, hi));
  if (out.empty() || (count && out.size() != count))
    throw UsageError(flag + " " + text + " needs " + (count ? std::to_string(count) : std::string("one or more")) +
                     " comma-separated numbers");
  return out;
}

int analyze(const Flags& f) {
  RunOptions o = load_options(f);
  if (auto c = f.get("--controller"))
    o.load.sets.push_back("controller=\"" + controller_name("--controller", *c) + "\"");
  an::AnalysisSpec spec;
  spec.config = io::load_config(o.load);
  if (auto t = f.get("--at")) spec.op.at_s = number("--at", *t, 0.0, 1e7);
  if (auto a = f.get("--attitude-deg")) {
    const auto v = number_list("--attitude-deg", *a, -180.0, 180.0, 3);
    spec.op.attitude_deg = engine::Vec3(v[0], v[1], v[2]);
  }
  if (auto u = f.get("--speed")) spec.op.speed_mps = number("--speed", *u, -5.0, 5.0);
  if (auto th = f.get("--theta")) {
    if (*th != "live" && *th != "frozen") throw UsageError("--theta " + *th + " is not a mode; valid: live, frozen");
    spec.op.estimates_live = *th == "live";
  }
  if (auto fr = f.get("--fr-hz")) spec.sim_frequencies_hz = number_list("--fr-hz", *fr, 1e-6, 1e6);
  if (auto a = f.get("--fr-amplitude")) spec.sim_amplitude_Nm = number("--fr-amplitude", *a, 1e-9, 1e3);
  spec.simulate = !f.has("--no-sim");
  const auto out = f.get("--out");
  const an::AnalysisResult r = an::analyze(spec);
  std::fputs(an::table_text(r).c_str(), stdout);
  if (o.json) write_json_file(*o.json, an::to_json(r));
  if (out) {
    fs::create_directories(*out);
    for (const auto& fig : render::analysis_figures(r)) {
      const fs::path p = fs::path(*out) / (fig.name + ".png");
      render::write_png(p, fig.chart.figure.image);
      std::printf("wrote %s\n", p.c_str());
    }
    write_json_file((fs::path(*out) / "analysis.json").string(), an::to_json(r));
  }
  return kExitOk;
}

}  // namespace

Command add_analyze_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("analyze", "Linearise the closed loop at an operating point: poles, margins, Bode");
  auto flags = std::make_shared<FlagSet>(cmd);
  add_load_flags(*flags);
  flags->value("--controller", "pid or adaptive (default: the config's)")
      .value("--at", "the operating point: the scenario's state at T seconds")
      .value("--attitude-deg", "the operating point: a trim at ROLL,PITCH,YAW degrees (default: level)")
      .value("--speed", "the trim's surge speed, m/s (-5 to 5; default 0)")
      .value("--theta", "the adaptive law's Theta-hat: live (states of the loop) or frozen")
      .value("--fr-hz", "frequencies (Hz, comma-separated) of the frequency response measured on the engine")
      .value("--fr-amplitude", "the injected sine's amplitude, N m (default 0.2)")
      .toggle("--no-sim", "skip the frequency response measured on the engine")
      .value("--out", "write the figures (pole map, Bode) and analysis.json to DIR");
  return {cmd, [flags] { return exit_code_of("error", [&] { return analyze(flags->collect()); }); }};
}

}  // namespace auvtune::app
