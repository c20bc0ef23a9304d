// One run of a sweep and its result line: simulate the expanded config, pick the kept metrics,
// write {"index", "seed", "status", "error", "parameters", "metrics", "timing"} as one JSON line.
// Everything but "timing" is a function of (spec, index) alone, so the same run gives the same
// bytes on any machine, in any order, in any shard.
#pragma once

#include <atomic>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "runner.hpp"
#include "spec.hpp"

#include "studies/engine_types.hpp"

namespace auvtune::studies::sweep {

// ok: ran to the end; diverged: stopped by the divergence check (metrics of what it ran);
// invalid: the drawn or listed values make a config the engine rejects (error says why); failed:
// an exception such as an I/O error. Failed runs are not finished: a rerun redoes them.
inline constexpr const char* kStatusOk = "ok";
inline constexpr const char* kStatusDiverged = "diverged";
inline constexpr const char* kStatusInvalid = "invalid";
inline constexpr const char* kStatusFailed = "failed";

struct RunRecord {
  uint64_t index = 0;
  std::string status;
  std::string line;                            // the JSON object, without the newline
  std::vector<std::optional<double>> metrics;  // in spec.metrics order; empty value: null
  std::vector<Json> metric_json;               // the same as written (integers stay integers)
  Json parameters;
  bool finished() const { return status != kStatusFailed; }
};

// What a metric name can reach: "run.*" and "segments[K].*" are paths into `auvtune run --json`'s
// metrics, "engine.*" into its engine report (timings excepted), and "steps.*" are aggregates over
// the segments that hold a step (README in config/sweeps/).
Json metric_document(const RunResult& r, const Config& cfg);
// Empty if `name` reaches a number (or null) in the document of a run of `base`; else why not.
std::string check_metric_name(const std::string& name, const Config& base);
// The metric's value in a run's document: a number (a flag as 0 or 1), or null.
Json metric_value(const Json& doc, const std::string& name);

// Thrown out of run_one when `cancel` is set while the run is under way: the run is abandoned and
// has no record (a rerun redoes it). Not a std::exception, so nothing takes it for a failed run.
struct RunAbandoned {};

// Runs one index. With time series on, writes timeseries_dir/run-<index>.csv (through a .part
// file renamed when complete, removed when the run is abandoned or fails). Checks `cancel` (if
// not null) at every control sample.
RunRecord run_one(const SweepSpec& spec, uint64_t index,
                  const std::filesystem::path& timeseries_dir,
                  const std::atomic<bool>* cancel = nullptr);

// A line read back from a results file. Empty when the line is torn, is the completion record,
// or does not belong to this sweep (an index out of range, a seed that is not the run's).
std::optional<RunRecord> parse_record(const SweepSpec& spec, const std::string& line);

// The same record without "timing": what must be equal between a whole run and a merge.
Json without_timing(const Json& record);

}  // namespace auvtune::studies::sweep
