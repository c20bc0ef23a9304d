// `auvtune sweep run|plan|run-shard|merge|slurm` (issue 6). Exit codes as for `auvtune run`: 0 ok
// (diverged or invalid runs are results, counted in the summary), 2 bad input with one line
// naming the field, 1 an I/O failure, failed runs, or a merge that lacks runs.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>

#include "commands.hpp"
#include "io/atomic_file.hpp"
#include "io/config_json.hpp"
#include "studies/sweep/sweep_dir.hpp"

namespace auvtune::app {
namespace {

namespace fs = std::filesystem;
namespace sw = studies::sweep;
using engine::ConfigError;

// The one operand of a sweep subcommand (SPEC or DIR).
const std::string& operand_of(const Flags& a, const std::string& sub, const char* name) {
  if (a.operands.size() != 1)
    throw UsageError("sweep " + sub + " takes one " + name + ", got " + std::to_string(a.operands.size()) +
                     " words that are not options");
  return a.operands[0];
}



sw::ExecuteOptions execute_options(const Flags& a, uint64_t already_done, uint64_t total) {
  sw::ExecuteOptions o;
  if (auto j = a.get("--jobs")) o.jobs = static_cast<int>(parse_count("--jobs", *j, 1, 4096));
  if (::isatty(STDOUT_FILENO)) {
    o.on_progress = [already_done, total](const sw::Progress& p) {
      const double rate = p.elapsed_s > 0 ? p.done / p.elapsed_s : 0.0;
      const double eta = rate > 0 ? (p.total - p.done) / rate : 0.0;
      std::printf("\r%llu/%llu runs  %.1f runs/s  ETA %s   ",
                  static_cast<unsigned long long>(already_done + p.done),
                  static_cast<unsigned long long>(total), rate,
                  rate > 0 ? duration_text(eta).c_str() : "-");
      if (p.done == p.total) std::printf("\n");
      std::fflush(stdout);
    };
  }
  return o;
}

struct LoadedSpec {
  sw::SweepSpec spec;
  bool force = false;
};

LoadedSpec load_spec(const Flags& a) {
  const std::string& path = a.operands.at(0);
  sw::SpecContext ctx;
  ctx.config_dir = config_dir_of(a);
  ctx.spec_dir = fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path().string();
  ctx.force = a.has("--force");
  return {sw::parse_spec(sw::read_spec_file(path), ctx), ctx.force};
}


// The end of a run or run-shard: what was done, and exit 1 if some runs failed.
int report_run(const sw::RunReport& r, const std::string& what) {
  if (r.dropped > 0)
    std::fprintf(
        stderr,
        "note: %zu unfinished or unreadable result lines were dropped and their runs redone\n",
        r.dropped);
  std::printf(
      "%s: %llu runs, %llu already done, %llu run now in %.2f s (%.1f runs/s)\n", what.c_str(),
      static_cast<unsigned long long>(r.in_scope), static_cast<unsigned long long>(r.already_done),
      static_cast<unsigned long long>(r.ran), r.wall_s, r.wall_s > 0 ? r.ran / r.wall_s : 0.0);
  if (r.failed > 0) {
    std::fprintf(stderr,
                 "error: %zu runs failed and are not finished (first: %s); rerun the same command "
                 "to retry them\n",
                 r.failed, r.first_error.c_str());
    return kExitFailure;
  }
  return kExitOk;
}

int sweep_run(const Flags& a) {
  operand_of(a, "run", "SPEC");
  if (!a.get("--out")) throw UsageError("sweep run needs --out DIR");
  const fs::path dir = *a.get("--out");
  const LoadedSpec ls = load_spec(a);
  const sw::SweepSpec& spec = ls.spec;
  sw::prepare_dir(dir, sw::make_plan(spec, 0, ls.force));
  const sw::ReadBack before = sw::read_results(dir / sw::kResultsFile, spec);
  const sw::RunReport r =
      sw::run_into(spec, dir / sw::kResultsFile, sw::all_indices(spec.runs), dir / sw::kTimeseriesDir,
                   execute_options(a, before.records.size(), spec.runs));
  const int rc = report_run(r, "sweep " + spec.name);
  if (rc != kExitOk) return rc;
  io::write_file_atomic(dir / sw::kSummaryFile, sw::summary_csv(spec, r.records));
  std::printf("results: %s, %s\n\n%s", (dir / sw::kResultsFile).c_str(),
              (dir / sw::kSummaryFile).c_str(), sw::summary_table(spec, r.records).c_str());
  return kExitOk;
}

uint64_t read_shard_count(const Flags& a, const sw::SweepSpec& spec) {
  if (!a.get("--shards")) throw UsageError("needs --shards N");
  return parse_count("--shards", *a.get("--shards"), 1,
                     std::max<uint64_t>(1, std::min<uint64_t>(spec.runs, 1000000)));
}

void print_plan(const fs::path& dir, const sw::SweepSpec& spec, uint64_t shards) {
  const uint64_t small = spec.runs / shards, big = small + (spec.runs % shards ? 1 : 0);
  std::printf("planned sweep %s: %llu runs in %llu shards of %llu%s runs, in %s\n",
              spec.name.c_str(), static_cast<unsigned long long>(spec.runs),
              static_cast<unsigned long long>(shards), static_cast<unsigned long long>(small),
              big != small ? (" or " + std::to_string(big)).c_str() : "", dir.c_str());
}

int sweep_plan(const Flags& a) {
  operand_of(a, "plan", "SPEC");
  if (!a.get("--out")) throw UsageError("sweep plan needs --out DIR");
  const fs::path dir = *a.get("--out");
  const LoadedSpec ls = load_spec(a);
  const uint64_t shards = read_shard_count(a, ls.spec);
  sw::prepare_dir(dir, sw::make_plan(ls.spec, shards, ls.force));
  fs::create_directories(dir / sw::kShardsDir);
  print_plan(dir, ls.spec, shards);
  std::printf(
      "run each shard K in 0..%llu (any machine sharing the folder, any order):\n"
      "  auvtune sweep run-shard %s --shard K\nthen: auvtune sweep merge %s\n",
      static_cast<unsigned long long>(shards - 1), dir.c_str(), dir.c_str());
  return kExitOk;
}

sw::LoadedPlan load_sharded_plan(const fs::path& dir) {
  sw::LoadedPlan p = sw::load_plan(dir);
  if (p.shards == 0)
    throw ConfigError("DIR", "usage error: " + dir.string() +
                                 " holds a local `sweep run`, not a sharded plan; valid: a folder "
                                 "from `sweep plan` or `sweep slurm`");
  return p;
}

int sweep_run_shard(const Flags& a) {
  const fs::path dir = operand_of(a, "run-shard", "DIR");
  const sw::LoadedPlan plan = load_sharded_plan(dir);
  std::string flag = "--shard", text;
  if (auto s = a.get("--shard")) {
    text = *s;
  } else if (const char* env = std::getenv("SLURM_ARRAY_TASK_ID")) {
    flag = "SLURM_ARRAY_TASK_ID", text = env;
  } else {
    throw UsageError(
        "sweep run-shard needs --shard K (or SLURM_ARRAY_TASK_ID, as in a Slurm array task)");
  }
  const std::string valid = "; valid: 0 to " + std::to_string(plan.shards - 1) + " (" +
                            dir.string() + " has " + std::to_string(plan.shards) + " shards)";
  const uint64_t shard = parse_count(flag, text, 0, plan.shards - 1, valid);
  const fs::path file = sw::shard_results_path(dir, shard);
  fs::create_directories(file.parent_path());
  const std::vector<uint64_t> indices = sw::shard_indices(plan.spec.runs, plan.shards, shard);
  const sw::ReadBack before = sw::read_results(file, plan.spec);
  const sw::RunReport r = sw::run_into(plan.spec, file, indices, dir / sw::kTimeseriesDir,
                                       execute_options(a, before.records.size(), indices.size()));
  return report_run(r, "shard " + std::to_string(shard) + " of " + std::to_string(plan.shards));
}

int sweep_merge(const Flags& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path dir = operand_of(a, "merge", "DIR");
  const sw::LoadedPlan plan = load_sharded_plan(dir);
  // Timing: how long the merge itself took (each run keeps its own in its line).
  const sw::MergeReport m = sw::merge_shards(
      dir, plan, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (!m.complete) {
    std::string lacking;
    uint64_t total = 0;
    for (const auto& [k, n] : m.missing) {
      if (lacking.size() < 200)
        lacking +=
            (lacking.empty() ? "" : ", ") + std::to_string(k) + " (" + std::to_string(n) + ")";
      total += n;
    }
    std::fprintf(stderr,
                 "error: %s is incomplete: %llu of %llu runs missing, in shards %s; run `auvtune "
                 "sweep run-shard %s "
                 "--shard K` for them (or resubmit the Slurm array), then merge again\n",
                 dir.c_str(), static_cast<unsigned long long>(total),
                 static_cast<unsigned long long>(plan.spec.runs), lacking.c_str(), dir.c_str());
    return kExitFailure;
  }
  std::printf("merged %llu runs from %llu shards: %s, %s\n\n%s",
              static_cast<unsigned long long>(m.records.size()),
              static_cast<unsigned long long>(plan.shards), (dir / sw::kResultsFile).c_str(),
              (dir / sw::kSummaryFile).c_str(), sw::summary_table(plan.spec, m.records).c_str());
  return kExitOk;
}

int sweep_slurm(const Flags& a) {
  operand_of(a, "slurm", "SPEC");
  if (!a.get("--out")) throw UsageError("sweep slurm needs --out DIR");
  const fs::path dir = fs::absolute(*a.get("--out")).lexically_normal();
  const LoadedSpec ls = load_spec(a);
  const uint64_t shards = read_shard_count(a, ls.spec);
  sw::SlurmOptions o;
  o.partition = a.get("--partition");
  o.time = a.get("--time");
  if (auto c = a.get("--cpus-per-task"))
    o.cpus_per_task = static_cast<int>(parse_count("--cpus-per-task", *c, 1, 1024));
  std::error_code ec;
  o.binary = fs::read_symlink("/proc/self/exe", ec);
  if (ec)
    throw std::runtime_error("cannot find the auvtune binary (/proc/self/exe): " + ec.message());
  sw::check_slurm_options(dir, o);
  sw::prepare_dir(dir, sw::make_plan(ls.spec, shards, ls.force));
  fs::create_directories(dir / sw::kShardsDir);
  fs::create_directories(dir / sw::kLogsDir);  // sbatch does not create the folder of --output
  const fs::path script = dir / sw::kSlurmScript;
  io::write_file_atomic(script, sw::slurm_script(dir, ls.spec, shards, o),
                            fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                fs::perms::others_read | fs::perms::others_exec);
  print_plan(dir, ls.spec, shards);
  std::printf(
      "wrote %s (an array of %llu tasks, %d CPU each). The folder and %s must be on a file system "
      "the\n"
      "compute nodes share. Submit, and merge when the array has finished:\n"
      "  sbatch %s\n  %s sweep merge %s\n"
      "or in one go, the merge as a job that waits for the array:\n"
      "  jid=$(sbatch --parsable %s) && sbatch --dependency=afterok:$jid --wrap '%s sweep merge "
      "%s'\n",
      script.c_str(), static_cast<unsigned long long>(shards), o.cpus_per_task, o.binary.c_str(),
      script.c_str(), o.binary.c_str(), dir.c_str(), script.c_str(), o.binary.c_str(), dir.c_str());
  if (shards > 1000)
    std::printf("note: Slurm's default MaxArraySize is 1001 (indices 0 to 1000)\n");
  return kExitOk;
}

}  // namespace

Command add_sweep_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("sweep", "Sweeps and Monte-Carlo studies: run, plan, run-shard, merge, slurm");
  cmd->require_subcommand(0, 1);
  cmd->allow_extras();
  struct Sub {
    std::shared_ptr<FlagSet> flags;
    int (*run)(const Flags&);
  };
  auto subs = std::make_shared<std::vector<Sub>>();
  auto add = [&](const char* name, const char* help, int (*fn)(const Flags&)) -> FlagSet& {
    subs->push_back({std::make_shared<FlagSet>(cmd->add_subcommand(name, help)), fn});
    return *subs->back().flags;
  };
  add("run", "Run every run of SPEC into --out DIR (resumes a folder left unfinished)", sweep_run)
      .operand("SPEC", "the sweep spec (config/sweeps/README.md)")
      .value("--out", "the sweep folder").value("--jobs", "parallel runs (default: one per core)")
      .toggle("--force", "allow a sweep of over 100,000 runs").value("--config-dir", "the config folder");
  add("plan", "Split SPEC into --shards N for a cluster", sweep_plan)
      .operand("SPEC", "the sweep spec").value("--shards", "how many shards").value("--out", "the sweep folder")
      .toggle("--force", "allow a sweep of over 100,000 runs").value("--config-dir", "the config folder");
  add("run-shard", "Run one shard of a planned sweep (K from SLURM_ARRAY_TASK_ID if --shard is absent)",
      sweep_run_shard)
      .operand("DIR", "the planned sweep folder").value("--shard", "the shard K").value("--jobs", "parallel runs");
  add("merge", "Merge a sharded sweep's results and write its summary", sweep_merge)
      .operand("DIR", "the planned sweep folder");
  add("slurm", "Plan SPEC and write the sbatch script of its job array", sweep_slurm)
      .operand("SPEC", "the sweep spec").value("--shards", "how many shards").value("--out", "the sweep folder")
      .value("--partition", "Slurm partition").value("--time", "Slurm time limit (e.g. 01:00:00)")
      .value("--cpus-per-task", "CPUs per shard").toggle("--force", "allow a sweep of over 100,000 runs")
      .value("--config-dir", "the config folder");
  return {cmd, [cmd, subs] {
            return exit_code_of("error", [&] {
              for (const auto& s : *subs)
                if (s.flags->command()->parsed()) return s.run(s.flags->collect());
              const auto extra = cmd->remaining();
              throw UsageError(extra.empty() ? "sweep needs a subcommand; valid: run, plan, run-shard, merge, slurm"
                                             : "unknown sweep subcommand '" + extra.front() +
                                                   "'; valid: run, plan, run-shard, merge, slurm");
            });
          }};
}

}  // namespace auvtune::app
