#include "commands.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "cli_errors.hpp"
#include "io/config_json.hpp"
#include "io/csv_writer.hpp"
#include "io/metrics_tables.hpp"
#include "io/results_json.hpp"
#include "runner.hpp"

namespace auvtune::cli {
namespace {

using engine::Config;
using engine::ConfigError;
using engine::RunResult;
using io::Json;

struct Options {
  io::LoadRequest load{io::default_config_dir(), "paper-table4", {}};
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
    cfg = io::load_config(o.load);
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
      "                [--workers N] [--web DIR] [--max-steps N] [--max-rows N]\n"
      "                [--max-data-bytes N] [--max-schedule-rows N] [--max-connections N]\n"
      "                [--max-connections-per-address N] [--request-timeout S] [--auth-timeout S]\n",
      stderr);
  print_sweep_usage();
}

int run_command(const std::vector<std::string>& args) {
  Options o;
  Config cfg;
  if (!parse_and_load(args, true, o, cfg)) return kExitBadInput;
  std::optional<io::CsvWriter> csv;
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
    out["config"] = io::to_json(cfg);
    out["metrics"] = io::to_json(r.metrics);
    out["engine"] = io::engine_report(r, t.wall_s, cfg);
    write_json_file(*o.json, out);
  }

  std::printf("# %s, %s controller: %ld steps in %.3f s wall (%.0fx real time)\n\n",
              cfg.scenario.name.c_str(), engine::to_string(cfg.controller), r.steps, t.wall_s,
              t.wall_s > 0 ? r.steps * cfg.physics.dt_s / t.wall_s : 0.0);
  std::fputs(io::run_table_md(r.metrics).c_str(), stdout);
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
  const io::Comparison c =
      io::compare_tables(pid.result.metrics, ad.result.metrics);
  std::printf("# %s: intrinsic PID vs vehicle-fixed adaptive\n\n%s", base.scenario.name.c_str(),
              c.table_md.c_str());
  const std::string& verdict = c.verdict;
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
    out["config"] = io::to_json(base);
    out["pid"] = {{"metrics", io::to_json(pid.result.metrics)},
                  {"engine", io::engine_report(pid.result, pid.wall_s, pid_cfg)}};
    out["adaptive"] = {{"metrics", io::to_json(ad.result.metrics)},
                       {"engine", io::engine_report(ad.result, ad.wall_s, ad_cfg)}};
    out["verdict"] = verdict;
    write_json_file(*o.json, out);
  }
  return diverged ? kExitDiverged : kExitOk;
}

}  // namespace auvtune::cli
