#include "commands.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "io/config_json.hpp"
#include "io/csv_writer.hpp"
#include "io/results_json.hpp"
#include "runner.hpp"

namespace auvtune::cli {
namespace {

using engine::Config;
using engine::ConfigError;
using engine::RunResult;
using engine::io::Json;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Options {
  engine::io::LoadRequest load{engine::io::default_config_dir(), "paper-table4", {}};
  std::optional<std::string> controller;
  std::optional<std::string> csv, json;
  long every = 1;
};

Options parse(const std::vector<std::string>& args, bool allow_run_flags) {
  Options o;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
      return args[++i];
    };
    if (a == "--scenario") o.load.scenario = value();
    else if (a == "--set") o.load.sets.push_back(value());
    else if (a == "--json") o.json = value();
    else if (a == "--config-dir") o.load.config_dir = value();
    else if (allow_run_flags && a == "--controller") {
      const std::string c = value();
      if (c != "pid" && c != "adaptive")
        throw UsageError("--controller " + c + " is not a controller; valid: pid, adaptive");
      o.controller = c;
    } else if (allow_run_flags && a == "--csv") o.csv = value();
    else if (allow_run_flags && a == "--every") {
      const std::string v = value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || n < 1 || n > 1000000)
        throw UsageError("--every " + v + " is out of range; valid: whole number in [1, 1000000]");
      o.every = n;
    } else {
      throw UsageError("unknown option '" + a + "'");
    }
  }
  // The flag wins over the files and --set: it is the most specific thing the user typed.
  if (o.controller) o.load.sets.push_back("controller=\"" + *o.controller + "\"");
  return o;
}

void write_json_file(const std::string& path, const Json& j) {
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path);
}

struct Timed {
  RunResult result;
  double wall_s;
};

Timed timed_run(const Config& cfg, const engine::SampleSink& sink) {
  engine::Simulation sim(cfg);
  // Wall time of the simulation loop alone (the figure `engine.wall_s` reports).
  const auto t0 = std::chrono::steady_clock::now();
  RunResult r = engine::run_to_end(sim, sink);
  const auto t1 = std::chrono::steady_clock::now();
  return {std::move(r), std::chrono::duration<double>(t1 - t0).count()};
}

std::string fmt_opt(const std::optional<double>& v, const char* fmt = "%.3f") {
  if (!v) return "not settled";
  char buf[32];
  std::snprintf(buf, sizeof buf, fmt, *v);
  return buf;
}

std::string fmt(double v, const char* f = "%.3f") {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string target_text(const engine::SegmentMetrics& s) {
  return "(" + fmt(s.target_deg[0], "%g") + ", " + fmt(s.target_deg[1], "%g") + ", " +
         fmt(s.target_deg[2], "%g") + ")";
}

std::string settling_cell(const engine::SegmentMetrics& s, bool two_pct) {
  if (!s.any_axis_defined) return "n/a";
  return fmt_opt(two_pct ? s.settling_2pct_s : s.settling_5pct_s);
}

// Refuses an unwritable --json before the run, not after it.
bool json_target_ok(const Options& o) {
  if (!o.json || std::ofstream(*o.json, std::ios::app)) return true;
  std::fprintf(stderr, "usage error: --json %s cannot be written\n", o.json->c_str());
  return false;
}

// Parses the options and resolves the config; on bad input prints its one line and returns
// false (the caller exits 2).
bool parse_and_load(const std::vector<std::string>& args, bool allow_run_flags, Options& o,
                    Config& cfg) {
  try {
    o = parse(args, allow_run_flags);
    cfg = engine::io::load_config(o.load);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "usage error: %s (auvtune --help shows the usage)\n", e.what());
    return false;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return false;
  }
  return json_target_ok(o);
}

}  // namespace

void print_usage() {
  std::fputs(
      "usage:\n"
      "  auvtune run --scenario NAME|FILE [--controller pid|adaptive] [--set PATH=JSON]...\n"
      "              [--csv FILE] [--json FILE] [--every N] [--config-dir DIR]\n"
      "  auvtune compare --scenario NAME|FILE [--set PATH=JSON]... [--json FILE]\n"
      "  auvtune serve [--host ADDR] [--port N] [--data DIR] [--scenario NAME|FILE]\n"
      "                [--allow-host NAME]... [--allow-origin ORIGIN]... [--stream-rate HZ]\n"
      "                [--workers N] [--web DIR]\n",
      stderr);
  print_sweep_usage();
  std::fputs("exit codes: 0 ok, 2 bad input, 3 the run diverged (partial results written)\n", stderr);
}

int run_command(const std::vector<std::string>& args) {
  Options o;
  Config cfg;
  if (!parse_and_load(args, true, o, cfg)) return kExitBadInput;
  std::optional<engine::io::CsvWriter> csv;
  if (o.csv) {
    try {
      csv.emplace(*o.csv);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "usage error: --csv: %s\n", e.what());
      return kExitBadInput;
    }
  }
  long n = 0;
  const long every = o.every;
  const Timed t = timed_run(cfg, [&](const engine::ControlSample& s) {
    if (csv && n++ % every == 0) csv->write(s);
  });
  if (csv && !csv->close()) {
    std::fprintf(stderr, "error: writing %s failed\n", o.csv->c_str());
    return kExitFailure;
  }

  const RunResult& r = t.result;
  if (o.json) {
    Json out;
    out["config"] = engine::io::to_json(cfg);
    out["metrics"] = engine::io::to_json(r.metrics);
    out["engine"] = engine::io::engine_report(r, t.wall_s, cfg);
    write_json_file(*o.json, out);
  }

  std::printf("# %s, %s controller: %ld steps in %.3f s wall (%.0fx real time)\n\n",
              cfg.scenario.name.c_str(), engine::to_string(cfg.controller), r.steps, t.wall_s,
              t.wall_s > 0 ? r.steps * cfg.physics.dt_s / t.wall_s : 0.0);
  std::printf("| seg | t (s) | target (phi, theta, psi) deg | settle 2%% (s) | settle 5%% (s) | "
              "overshoot %% | IAE (deg s) | final err (deg) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const auto& s : r.metrics.segments) {
    std::printf("| %d | %g | %s | %s | %s | %s | %.3f | %.3f |\n", s.index, s.t_start_s,
                target_text(s).c_str(), settling_cell(s, true).c_str(),
                settling_cell(s, false).c_str(),
                s.any_axis_defined ? fmt(s.max_overshoot_pct, "%.1f").c_str() : "n/a",
                s.geodesic_iae_deg_s, s.final_error_deg);
  }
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

int compare_command(const std::vector<std::string>& args) {
  Options o;
  Config base;
  if (!parse_and_load(args, false, o, base)) return kExitBadInput;
  Config pid_cfg = base, ad_cfg = base;
  pid_cfg.controller = engine::ControllerKind::kPid;
  ad_cfg.controller = engine::ControllerKind::kAdaptive;
  const Timed pid = timed_run(pid_cfg, {});
  const Timed ad = timed_run(ad_cfg, {});
  const auto& P = pid.result.metrics.segments;
  const auto& A = ad.result.metrics.segments;

  std::printf("# %s: intrinsic PID vs vehicle-fixed adaptive\n\n", base.scenario.name.c_str());
  std::printf(
      "| seg | t (s) | target deg | 2%% PID | 2%% adaptive | 5%% PID | 5%% adaptive | "
      "overshoot %% PID | overshoot %% adaptive | IAE PID | IAE adaptive | energy PID | "
      "energy adaptive | peak Nm PID | peak Nm adaptive | sat %% PID | sat %% adaptive |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int settled_p = 0, settled_a = 0, defined = 0;
  double sum_p = 0, sum_a = 0;
  int both = 0;
  for (size_t k = 0; k < std::min(P.size(), A.size()); ++k) {
    const auto &p = P[k], &a = A[k];
    auto os = [](const engine::SegmentMetrics& s) {
      return s.any_axis_defined ? fmt(s.max_overshoot_pct, "%.1f") : std::string("n/a");
    };
    std::printf("| %d | %g | %s | %s | %s | %s | %s | %s | %s | %.2f | %.2f | %.1f | %.1f | %.1f | "
                "%.1f | %.1f | %.1f |\n",
                p.index, p.t_start_s, target_text(p).c_str(), settling_cell(p, true).c_str(),
                settling_cell(a, true).c_str(), settling_cell(p, false).c_str(),
                settling_cell(a, false).c_str(), os(p).c_str(), os(a).c_str(),
                p.geodesic_iae_deg_s, a.geodesic_iae_deg_s, p.control_energy_N2m2s,
                a.control_energy_N2m2s, p.peak_torque_Nm, a.peak_torque_Nm,
                100 * p.saturated_share, 100 * a.saturated_share);
    if (!p.any_axis_defined) continue;
    ++defined;
    settled_p += p.settling_2pct_s.has_value();
    settled_a += a.settling_2pct_s.has_value();
    if (p.settling_2pct_s && a.settling_2pct_s) {
      ++both;
      sum_p += *p.settling_2pct_s;
      sum_a += *a.settling_2pct_s;
    }
  }

  // The verdict comes from the numbers: more steps settled to 2 % wins; on a tie, the lower
  // mean 2 % settling time over the steps both settled.
  std::string verdict;
  const std::string tally = "2 % settling in " + std::to_string(settled_a) + " of " +
                            std::to_string(defined) + " steps for the adaptive controller, " +
                            std::to_string(settled_p) + " of " + std::to_string(defined) +
                            " for the PID";
  const std::string means =
      both > 0 ? "; mean over the " + std::to_string(both) + " both settled: adaptive " +
                     fmt(sum_a / both, "%.2f") + " s, PID " + fmt(sum_p / both, "%.2f") + " s"
               : "";
  if (defined == 0) verdict = "no setpoint step in this schedule, nothing to compare";
  else if (settled_a == 0 && settled_p == 0) verdict = "neither controller settles to 2 % in any step";
  else if (settled_a != settled_p || both == 0 || sum_a != sum_p) {
    const bool adaptive_wins = settled_a != settled_p ? settled_a > settled_p : sum_a < sum_p;
    verdict = std::string(adaptive_wins ? "the adaptive controller" : "the intrinsic PID") +
              " settles faster: " + tally + means;
  } else {
    verdict = "a tie: " + tally + means;
  }
  std::printf("\nVerdict: %s.\n", verdict.c_str());

  bool diverged = false;
  for (const auto* t : {&pid, &ad}) {
    if (t->result.fault) {
      std::fprintf(stderr, "run stopped: %s\n", t->result.fault->c_str());
      diverged = true;
    }
  }
  if (o.json) {
    Json out;
    out["config"] = engine::io::to_json(base);
    out["pid"] = {{"metrics", engine::io::to_json(pid.result.metrics)},
                  {"engine", engine::io::engine_report(pid.result, pid.wall_s, pid_cfg)}};
    out["adaptive"] = {{"metrics", engine::io::to_json(ad.result.metrics)},
                       {"engine", engine::io::engine_report(ad.result, ad.wall_s, ad_cfg)}};
    out["verdict"] = verdict;
    write_json_file(*o.json, out);
  }
  return diverged ? kExitDiverged : kExitOk;
}

}  // namespace auvtune::cli
