#include "sweep_dir.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <regex>

#include "io/atomic_file.hpp"

namespace auvtune::studies::sweep {
namespace fs = std::filesystem;
namespace {

void make_dir(const fs::path& dir) {
  std::error_code ec;
  const bool created = fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  if (created)
    io::fsync_directory(dir.parent_path().empty() ? fs::path(".") : dir.parent_path());
}

// The temporaries of MCAP recordings a kill left behind (".run-I.mcap.tmp-XXXXXX", named by
// mkstemp), for the runs about to be redone only: other shards may be writing theirs.
void remove_stale_recordings(const fs::path& dir, const std::vector<uint64_t>& todo) {
  if (todo.empty()) return;
  std::vector<uint64_t> sorted(todo);
  std::sort(sorted.begin(), sorted.end());
  static const std::regex name(R"(\.run-([0-9]+)\.mcap\.tmp-.*)");
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::smatch m;
    const std::string leaf = it->path().filename().string();
    if (!std::regex_match(leaf, m, name)) continue;
    const uint64_t i = std::strtoull(m[1].str().c_str(), nullptr, 10);
    if (std::binary_search(sorted.begin(), sorted.end(), i)) {
      std::error_code rm;
      fs::remove(it->path(), rm);
    }
  }
}

// Characters an #SBATCH line and an unquoted shell word carry as they are.
bool plain_path(const std::string& s) {
  static const std::regex ok("[A-Za-z0-9_./+:@%=,-]+");
  return std::regex_match(s, ok);
}

}  // namespace

Json make_plan(const SweepSpec& spec, uint64_t shards, bool force) {
  Json p;
  p["format"] = kPlanFormat;
  p["name"] = spec.name;
  p["runs"] = spec.runs;
  p["shards"] = shards;
  p["force"] = force;
  p["spec"] = spec.source;
  p["base_config"] = spec.base_doc;
  return p;
}

void prepare_dir(const fs::path& dir, const Json& plan) {
  const fs::path file = dir / kPlanFile;
  if (fs::exists(file)) {
    const std::optional<Json> old = io::read_json_file(file);
    if (!old)
      throw ConfigError("--out",
                        "usage error: --out " + dir.string() + " has an unreadable " + kPlanFile);
    auto same = [&](const char* key) { return old->contains(key) && (*old)[key] == plan[key]; };
    std::string what;
    if (!same("spec"))
      what = "another spec";
    else if (!same("base_config"))
      what = "the same spec on another base config (config/ or the scenario changed)";
    else if (!same("shards")) {
      const uint64_t n = (*old)["shards"].get<uint64_t>();
      what = n == 0 ? std::string("this spec as a local `sweep run`")
                    : "this spec planned in " + std::to_string(n) + " shards";
    }
    if (!what.empty())
      throw ConfigError("--out", "usage error: --out " + dir.string() + " holds " + what +
                                     "; valid: a new folder, or the same spec to resume");
    return;  // the same sweep: resume
  }
  make_dir(dir);
  io::write_file_atomic(file, plan.dump(2) + "\n");
}

LoadedPlan load_plan(const fs::path& dir) {
  const fs::path file = dir / kPlanFile;
  const std::optional<Json> plan = io::read_json_file(file);
  if (!plan || !plan->is_object() || plan->value("format", "") != kPlanFormat ||
      !plan->contains("spec") || !plan->contains("base_config") ||
      !(*plan)["shards"].is_number_unsigned())
    throw ConfigError(
        "DIR",
        "usage error: " + dir.string() + " has no sweep plan (" + file.string() +
            " is missing or not one); valid: a folder from `auvtune sweep plan` or `sweep slurm`");
  LoadedPlan out;
  out.plan = *plan;
  out.spec =
      parse_spec_resolved((*plan)["spec"], (*plan)["base_config"], plan->value("force", false));
  out.shards = (*plan)["shards"].get<uint64_t>();
  return out;
}

std::vector<uint64_t> all_indices(uint64_t runs) {
  std::vector<uint64_t> v(runs);
  for (uint64_t i = 0; i < runs; ++i) v[i] = i;
  return v;
}

std::vector<uint64_t> shard_indices(uint64_t runs, uint64_t shards, uint64_t shard) {
  std::vector<uint64_t> v;
  for (uint64_t i = shard; i < runs; i += shards) v.push_back(i);
  return v;
}

fs::path shard_results_path(const fs::path& dir, uint64_t shard) {
  char name[40];
  std::snprintf(name, sizeof name, "shard-%04llu.jsonl", static_cast<unsigned long long>(shard));
  return dir / kShardsDir / name;
}

RunReport run_into(const SweepSpec& spec, const fs::path& results_path,
                   const std::vector<uint64_t>& indices, const fs::path& timeseries_dir,
                   const ExecuteOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (spec.timeseries_every > 0 || spec.mcap_every > 0) make_dir(timeseries_dir);
  ResultsFile out(results_path, spec);
  RunReport rep;
  rep.in_scope = indices.size();
  rep.dropped = out.dropped();
  std::vector<uint64_t> todo;
  for (uint64_t i : indices) {
    if (out.has(i))
      ++rep.already_done;
    else
      todo.push_back(i);
  }
  if (spec.mcap_every > 0) remove_stale_recordings(timeseries_dir, todo);
  execute(spec, todo, out, timeseries_dir, options);
  rep.failed = out.failed();
  rep.cancelled = options.cancel && options.cancel->load();
  // Runs attempted now: the finished ones of todo, and the failed ones.
  rep.ran = rep.failed;
  for (uint64_t i : todo) rep.ran += out.has(i);
  rep.first_error = out.first_error();
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Sorted with a completion record only once every run is finished; a rerun of a complete file
  // leaves it as it is.
  if (rep.failed == 0 && !rep.cancelled && (!out.completed() || rep.ran > 0))
    out.finalize(rep.wall_s);
  rep.records = out.records();
  return rep;
}

MergeReport merge_shards(const fs::path& dir, const LoadedPlan& plan, double wall_s) {
  MergeReport rep;
  for (uint64_t k = 0; k < plan.shards; ++k) {
    ReadBack back = read_results(shard_results_path(dir, k), plan.spec);
    uint64_t have = 0;
    for (auto& [i, r] : back.records) {
      if (i % plan.shards != k) continue;  // not this shard's: never trusted
      rep.records.emplace(i, std::move(r));
      ++have;
    }
    const uint64_t expected = shard_indices(plan.spec.runs, plan.shards, k).size();
    if (have < expected) rep.missing.emplace_back(k, expected - have);
  }
  rep.complete = rep.missing.empty();
  if (rep.complete) {
    io::write_file_atomic(dir / kResultsFile, results_text(rep.records, wall_s));
    io::write_file_atomic(dir / kSummaryFile, summary_csv(plan.spec, rep.records));
  }
  return rep;
}

void check_slurm_options(const fs::path& dir, const SlurmOptions& o) {
  static const std::regex time_re(
      "([0-9]+|[0-9]+:[0-9]{1,2}|[0-9]+:[0-9]{1,2}:[0-9]{1,2}|[0-9]+-[0-9]+|[0-9]+-[0-9]+:[0-9]{1,"
      "2}|"
      "[0-9]+-[0-9]+:[0-9]{1,2}:[0-9]{1,2}|UNLIMITED|INFINITE)");
  if (o.time && !std::regex_match(*o.time, time_re))
    throw ConfigError(
        "--time",
        "usage error: --time " + *o.time +
            " is not a Slurm time; valid: MIN, MIN:SEC, H:MIN:SEC, D-H, D-H:MIN, D-H:MIN:SEC");
  static const std::regex part_re("[A-Za-z0-9_.,-]{1,128}");
  if (o.partition && !std::regex_match(*o.partition, part_re))
    throw ConfigError("--partition",
                      "usage error: --partition " + *o.partition +
                          " is not a partition name; valid: letters, digits, _ . , -");
  if (!plain_path(fs::absolute(dir).lexically_normal().string()))
    throw ConfigError("--out", "usage error: --out " + dir.string() +
                                   " holds characters an #SBATCH line cannot carry; valid: "
                                   "letters, digits, _ . / + : @ % = , -");
  if (!plain_path(o.binary.string()))
    throw ConfigError("--out", "usage error: the auvtune binary's path " + o.binary.string() +
                                   " holds characters an #SBATCH script cannot carry");
}

std::string slurm_script(const fs::path& dir, const SweepSpec& spec, uint64_t shards,
                         const SlurmOptions& o) {
  const std::string d = fs::absolute(dir).lexically_normal().string();
  std::string job = "auvtune-";
  for (char c : spec.name.substr(0, 40))
    job += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  std::string s;
  s += "#!/bin/bash\n";
  s += "# Written by `auvtune sweep slurm`: sweep \"" + job.substr(8) + "\", " +
       std::to_string(spec.runs) + " runs in " + std::to_string(shards) +
       " shards (shard K runs the indices i with i % " + std::to_string(shards) + " == K).\n";
  s += "# Submit: sbatch " + d + "/" + kSlurmScript + "\n";
  s += "# Then:   " + o.binary.string() + " sweep merge " + d + "\n";
  s += "# Tasks that fail or are cancelled can be resubmitted as they are: each resumes its "
       "shard.\n";
  s += "#SBATCH --job-name=" + job + "\n";
  s += "#SBATCH --array=0-" + std::to_string(shards - 1) + "\n";
  s += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  s += "#SBATCH --output=" + d + "/" + kLogsDir + "/shard-%a.out\n";
  if (o.partition) s += "#SBATCH --partition=" + *o.partition + "\n";
  if (o.time) s += "#SBATCH --time=" + *o.time + "\n";
  s += "set -euo pipefail\n";
  // The shard comes from SLURM_ARRAY_TASK_ID; one thread per CPU Slurm gave the task.
  s += "exec " + o.binary.string() + " sweep run-shard " + d +
       " --jobs \"${SLURM_CPUS_PER_TASK:-1}\"\n";
  return s;
}

}  // namespace auvtune::studies::sweep
