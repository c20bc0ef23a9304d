// A sweep's folder. `sweep run` and `sweep plan` write plan.json (the spec, the base config it
// resolved to, the run count and the shard count) so that every later step reads the sweep from
// the folder alone, on any machine of a cluster with the folder on a shared file system:
//   DIR/plan.json             {"format", "name", "runs", "shards" (0: local), "force", "spec",
//                              "base_config"}
//   DIR/results.jsonl         every run in index order, then the completion record
//   DIR/summary.csv           one row per run: index, seed, status, parameters, metrics
//   DIR/shards/shard-K.jsonl  shard K's runs (index % shards == K), same format
//   DIR/timeseries/run-I.csv  with "timeseries" on
//   DIR/timeseries/run-I.mcap with "mcap" on (written as .run-I.mcap.tmp-*; a run redone sweeps its own)
//   DIR/sweep.sbatch, DIR/logs/  from `sweep slurm`
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "executor.hpp"

#include "studies/engine_types.hpp"

namespace auvtune::studies::sweep {

inline constexpr const char* kPlanFile = "plan.json";
inline constexpr const char* kResultsFile = "results.jsonl";
inline constexpr const char* kSummaryFile = "summary.csv";
inline constexpr const char* kShardsDir = "shards";
inline constexpr const char* kTimeseriesDir = "timeseries";
inline constexpr const char* kSlurmScript = "sweep.sbatch";
inline constexpr const char* kLogsDir = "logs";
inline constexpr const char* kPlanFormat = "auvtune-sweep/1";

Json make_plan(const SweepSpec& spec, uint64_t shards, bool force);
// Creates `dir` (and shards/, timeseries/ as needed) and writes plan.json; a folder that already
// has one must hold the same sweep (spec, base config, shards), else ConfigError("--out"): a
// rerun resumes, a different spec never mixes with old results.
void prepare_dir(const std::filesystem::path& dir, const Json& plan);

struct LoadedPlan {
  Json plan;
  SweepSpec spec;
  uint64_t shards = 0;
};
// ConfigError("DIR") when the folder has no readable plan.json.
LoadedPlan load_plan(const std::filesystem::path& dir);

// 0, 1, ..., runs - 1: every index of a sweep.
std::vector<uint64_t> all_indices(uint64_t runs);

// Shard k of n holds the indices i with i % n == k: strided, so that a slow corner of a grid
// (say, the high gains that saturate) spreads over every shard.
std::vector<uint64_t> shard_indices(uint64_t runs, uint64_t shards, uint64_t shard);
std::filesystem::path shard_results_path(const std::filesystem::path& dir, uint64_t shard);

struct RunReport {
  uint64_t in_scope = 0;      // runs this call is responsible for
  uint64_t already_done = 0;  // found finished in the results file
  uint64_t ran = 0;
  size_t failed = 0;   // failed runs (not finished; a rerun redoes them)
  size_t dropped = 0;  // torn or foreign lines dropped at open
  bool cancelled = false;  // ExecuteOptions::cancel was set: not every run is done
  std::string first_error;
  double wall_s = 0.0;
  std::map<uint64_t, RunRecord> records;  // the finished runs
};
// Runs what is left of `indices` into `results_path` and, when every one has finished, rewrites
// it in index order with the completion record.
RunReport run_into(const SweepSpec& spec, const std::filesystem::path& results_path,
                   const std::vector<uint64_t>& indices,
                   const std::filesystem::path& timeseries_dir, const ExecuteOptions& options);

struct MergeReport {
  bool complete = false;
  std::vector<std::pair<uint64_t, uint64_t>> missing;  // (shard, runs missing) for each short shard
  std::map<uint64_t, RunRecord> records;
};
// Gathers the shards' finished runs; when all are there, writes results.jsonl and summary.csv
// exactly as `sweep run` would (apart from timings).
MergeReport merge_shards(const std::filesystem::path& dir, const LoadedPlan& plan, double wall_s);

struct SlurmOptions {
  std::optional<std::string> partition;
  std::optional<std::string> time;  // Slurm's formats: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S
  int cpus_per_task = 1;
  std::filesystem::path binary;  // the auvtune that the array tasks run
};
// Throws ConfigError("--time" / "--partition" / "--out") for values the script cannot carry.
void check_slurm_options(const std::filesystem::path& dir, const SlurmOptions& o);
// The sbatch script: --array=0-(shards-1), one `auvtune sweep run-shard DIR` per task (the shard
// from SLURM_ARRAY_TASK_ID), logs under DIR/logs/.
std::string slurm_script(const std::filesystem::path& dir, const SweepSpec& spec, uint64_t shards,
                         const SlurmOptions& o);

}  // namespace auvtune::studies::sweep
