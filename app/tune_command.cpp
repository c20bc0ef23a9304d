// `auvtune tune SPEC --out DIR [--jobs N] [--config-dir DIR]` (issue 13): finds the gains, then
// checks the claim by running the best gains again through `auvtune run`'s own path (config
// files, scenario, --set list), beside the starting gains and the other controller.
// Exit codes: 0 ok, 2 bad input naming the field, 1 an I/O failure or no feasible candidate.
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "io/metrics_tables.hpp"
#include "run_common.hpp"
#include "studies/tune/tuner.hpp"

namespace auvtune::app {
namespace {

namespace fs = std::filesystem;
namespace tn = studies::tune;
using io::Json;


std::string num(const std::optional<double>& v, const char* f = "%.4g") {
  if (!v) return "-";
  char buf[40];
  std::snprintf(buf, sizeof buf, f, *v);
  return buf;
}

// One re-run of a scenario through `auvtune run`'s path.
struct Rerun {
  std::string label;
  engine::Config cfg;
  engine::RunResult result;
  std::vector<std::optional<double>> q;
};

Rerun rerun(const tn::TuneSpec& spec, const std::string& scenario, const std::string& label,
            std::vector<std::string> sets) {
  Rerun r;
  r.label = label;
  r.cfg = io::load_config({spec.config_dir, scenario, std::move(sets)});
  r.result = timed_run(r.cfg, {}).result;
  r.q = tn::run_quantities(spec, r.result, r.cfg);
  return r;
}

std::string table(const tn::TuneSpec& spec, const std::vector<Rerun>& runs) {
  std::string out = "| metric |";
  for (const auto& r : runs) out += " " + r.label + " |";
  out += "\n|---|";
  for (size_t k = 0; k < runs.size(); ++k) out += "---|";
  out += "\n";
  auto row = [&](const std::string& name, auto cell) {
    out += "| " + name + " |";
    for (const auto& r : runs) out += " " + cell(r) + " |";
    out += "\n";
  };
  const auto qs = spec.quantities();
  for (size_t k = 0; k < qs.size(); ++k)
    row(qs[k]->label, [&](const Rerun& r) { return num(r.q[k]); });
  row("steps settled 2 %", [](const Rerun& r) {
    int n = 0, settled = 0;
    for (const auto& s : r.result.metrics.segments)
      if (s.any_axis_defined) ++n, settled += s.settling_2pct_s.has_value();
    return std::to_string(settled) + " of " + std::to_string(n);
  });
  row("max overshoot %", [](const Rerun& r) {
    double m = 0;
    for (const auto& s : r.result.metrics.segments)
      if (s.any_axis_defined) m = std::max(m, s.max_overshoot_pct);
    return num(m, "%.2f");
  });
  row("IAE (deg s)", [](const Rerun& r) { return num(r.result.metrics.geodesic_iae_deg_s, "%.2f"); });
  row("energy (N^2 m^2 s)", [](const Rerun& r) { return num(r.result.metrics.control_energy_N2m2s, "%.1f"); });
  row("peak torque (N m)", [](const Rerun& r) { return num(r.result.metrics.peak_torque_Nm, "%.2f"); });
  row("saturated share", [](const Rerun& r) { return num(r.result.metrics.saturated_share, "%.3f"); });
  row("diverged", [](const Rerun& r) { return std::string(r.result.fault ? "yes" : "no"); });
  return out;
}

std::string values_text(const Json& values) {
  std::string s;
  for (auto it = values.begin(); it != values.end(); ++it) {
    s += "  " + it.key() + " = ";
    if (it->is_array()) {
      s += "[";
      for (size_t k = 0; k < it->size(); ++k) s += (k ? ", " : "") + num((*it)[k].get<double>(), "%.5g");
      s += "]";
    } else {
      s += num(it->get<double>(), "%.5g");
    }
    s += "\n";
  }
  return s;
}

int tune(const Flags& a) {
  if (a.operands.size() != 1)
    throw UsageError("tune takes one SPEC, got " + std::to_string(a.operands.size()) +
                     " words that are not options");
  if (!a.get("--out")) throw UsageError("tune needs --out DIR");
  const std::string& path = a.operands[0];
  tn::TuneContext ctx;
  ctx.config_dir = config_dir_of(a);
  ctx.spec_dir = fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path().string();
  const tn::TuneSpec spec = tn::parse_tune_spec(studies::sweep::read_spec_file(path), ctx);
  tn::TuneOptions o;
  if (auto j = a.get("--jobs")) o.jobs = static_cast<int>(parse_count("--jobs", *j, 1, 4096));
  const fs::path dir = *a.get("--out");
  tn::prepare_dir(dir, tn::make_plan(spec));
  const bool tty = ::isatty(STDOUT_FILENO);
  uint64_t last_tenth = 0;
  o.on_progress = [&](const tn::TuneProgress& p) {
    const uint64_t fresh = p.done - p.reused;
    const double rate = p.elapsed_s > 0 ? fresh / p.elapsed_s : 0.0;
    const double eta = rate > 0 && p.total > p.done ? (p.total - p.done) / rate : 0.0;
    const uint64_t tenth = p.total ? 10 * p.done / p.total : 0;
    if (!tty && tenth == last_tenth) return;  // a log gets a line per tenth of the budget
    last_tenth = tenth;
    std::printf("%s%llu/%llu evaluations%s  best %s  ETA %s%s", tty ? "\r" : "",
                static_cast<unsigned long long>(p.done), static_cast<unsigned long long>(p.total),
                p.reused ? (" (" + std::to_string(p.reused) + " reused)").c_str() : "",
                num(p.best).c_str(), rate > 0 ? duration_text(eta).c_str() : "-", tty ? "   " : "\n");
    std::fflush(stdout);
  };
  const tn::TuneResult r = tn::run_tune(spec, dir, o);
  if (tty) std::printf("\n");
  std::printf("tune %s: %zu evaluations (%llu reused from %s) in %.1f s\n", spec.name.c_str(),
              r.records.size(), static_cast<unsigned long long>(r.reused), dir.c_str(), r.wall_s);
  if (r.cancelled) return kExitFailure;
  if (!r.best) {
    std::fprintf(stderr, "error: no feasible candidate in %zu evaluations", r.records.size());
    if (!r.records.empty() && !r.records.back().e.why.empty())
      std::fprintf(stderr, " (the last: %s)", r.records.back().e.why.c_str());
    std::fprintf(stderr, "; widen the bounds or the limits, or raise optimizer.budget\n");
    return kExitFailure;
  }
  const tn::EvalRecord& best = r.records[*r.best];
  std::printf("best objective %.6g at evaluation %zu (task %llu, eval %llu)%s\n", *best.e.objective,
              *r.best + 1, static_cast<unsigned long long>(best.task),
              static_cast<unsigned long long>(best.eval),
              r.start && r.records[*r.start].e.objective
                  ? (", from " + num(r.records[*r.start].e.objective) + " at the start").c_str()
                  : "");
  std::printf("%s", values_text(best.e.values).c_str());
  std::printf("files: %s, %s, %s%s\n", (dir / tn::kEvaluationsFile).c_str(), (dir / tn::kBestFile).c_str(),
              (dir / tn::kConvergenceFile).c_str(),
              spec.pareto ? (", " + (dir / tn::kParetoFile).string()).c_str() : "");

  // The check: the best gains again through `auvtune run`'s path, beside the start and the other
  // controller with the config's gains.
  const std::vector<std::string> best_set = tn::set_list(spec, best.e.values);
  const std::vector<std::string> start_set =
      r.start ? tn::set_list(spec, r.records[*r.start].e.values) : std::vector<std::string>{};
  std::vector<std::string> other_set = tn::spec_sets(spec);
  other_set.push_back("controller=\"" + spec.other_controller + "\"");
  bool reproduced = true;
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    const std::string& name = spec.scenarios[s].name;
    const std::string& load_as = spec.scenarios[s].load_as;
    std::vector<Rerun> runs;
    if (r.start) runs.push_back(rerun(spec, load_as, spec.controller + " start", start_set));
    runs.push_back(rerun(spec, load_as, spec.controller + " tuned", best_set));
    runs.push_back(rerun(spec, load_as, spec.other_controller, other_set));
    std::printf("\n## %s: re-run with `auvtune run --scenario %s --set ...` (best.json's set)\n\n%s",
                name.c_str(), load_as.c_str(), table(spec, runs).c_str());
    const Rerun& tuned = runs[r.start ? 1 : 0];
    if (!spec.robust) {
      // Without draws the evaluation was this very run: every quantity must be equal, bit for bit.
      const bool same = tuned.q == best.e.scenarios[s].draws[0].q;
      reproduced = reproduced && same;
      std::printf("\nre-run reproduces the recorded metrics exactly: %s\n", same ? "yes" : "NO");
    } else {
      std::printf("\n(the nominal plant; the tune's figures are the %s over %llu draws)\n",
                  tn::to_string(spec.aggregate), static_cast<unsigned long long>(spec.draws));
    }
    const Rerun& other = runs.back();
    const bool pid_tuned = spec.controller == "pid";
    const io::Comparison c = io::compare_tables(pid_tuned ? tuned.result.metrics : other.result.metrics,
                                                pid_tuned ? other.result.metrics : tuned.result.metrics);
    std::printf("\ntuned %s against %s, per segment:\n\n%s\nVerdict: %s.\n", spec.controller.c_str(),
                spec.other_controller.c_str(), c.table_md.c_str(), c.verdict.c_str());
  }
  if (!reproduced) {
    std::fprintf(stderr, "error: the re-run of the best gains does not reproduce the recorded metrics\n");
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

Command add_tune_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("tune", "Tune a controller's gains on scenarios, robust to model error (NLopt)");
  auto flags = std::make_shared<FlagSet>(cmd);
  flags->operand("SPEC", "the tune spec (config/tunes/README.md)")
      .value("--out", "the tune folder (rerun the same command to resume)")
      .value("--jobs", "parallel runs (default: one per core)")
      .value("--config-dir", "the config folder");
  return {cmd, [flags] { return exit_code_of("error", [&] { return tune(flags->collect()); }); }};
}

}  // namespace auvtune::app
