// A sweep spec (config/sweeps/README.md): a base scenario and controller, parameters over any
// config path that `auvtune run --set` accepts (a list of values, a range with a count, or a
// distribution drawn with a seed), the metrics to keep and how to rank them. Parsed and validated
// in one place (STYLE.md 5, 8): every error is a ConfigError naming the spec field.
//
// Runs: grid parameters make a Cartesian product (the first parameter varies slowest), and each
// grid point is run `samples` times with fresh draws of the distribution parameters, so
//   index = grid_index * samples + sample,   runs = (product of grid sizes) * samples.
// The seed of run k is splitmix64_at(seed, k), or with `paired` splitmix64_at(seed, sample), so
// that every grid point (say both controllers) meets the same perturbed vehicles. Parameter p's
// draws come from SplitMix64(splitmix64_at(run seed, p)): adding a parameter changes no other
// parameter's numbers.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/config_json.hpp"

#include "studies/engine_types.hpp"

namespace auvtune::studies::sweep {

using io::Json;

// More runs than this need --force: a typo in a count should not start a month of computing.
inline constexpr uint64_t kMaxRunsWithoutForce = 1000000;
// Even with --force: `sweep run` and `merge` hold every run's line in memory (about 1 KB each).
inline constexpr uint64_t kMaxRunsWithForce = 100000000;

enum class DistributionKind { kUniform, kNormal, kRelative };

struct Distribution {
  DistributionKind kind = DistributionKind::kUniform;
  double min = 0.0, max = 0.0;  // uniform bounds; normal's optional truncation
  bool truncated = false;       // normal: redraw outside [min, max]
  double mean = 0.0, sd = 1.0;  // normal
  double fraction = 0.0;        // relative: base x (1 + U(-fraction, fraction))
};

struct Parameter {
  std::string name;                // column name; defaults to the (first) path
  std::vector<std::string> paths;  // config paths, all set to this parameter's value
  std::vector<Json> values;        // grid values (a range is expanded at parse time)
  std::optional<Distribution> distribution;
  // Numbers drawn per run: 0 for a scalar target, n for an array of n numbers (one each).
  size_t width = 0;
  // Per path: the base value there (relative draws scale it) and whether a single number set
  // there is spread over an array of numbers ("kp": 80 means [80, 80, 80]).
  std::vector<Json> base;
  std::vector<bool> broadcast;
  std::vector<std::string> columns;  // summary.csv columns (name, or name[i] per component)
  bool is_grid() const { return !distribution.has_value(); }
};

struct RankKey {
  std::string metric;
  bool descending = false;  // "order": "max"
};

struct SweepSpec {
  Json source;  // the spec as given (stored in plan.json)
  std::string name;
  Json base_doc;  // resolved config document every run starts from
  std::vector<Parameter> parameters;
  uint64_t seed = 0;
  uint64_t samples = 1;
  bool paired = false;
  std::vector<std::string> metrics;
  std::vector<RankKey> rank_by;
  int top = 10;
  long timeseries_every = 0;  // 0: no time series; else a CSV row every N samples
  // "mcap": the run recorded as MCAP (io/mcap_recording.hpp), DIR/timeseries/run-I.mcap: 0 none,
  // else every N-th sample; zstd unless "compression": "none".
  long mcap_every = 0;
  bool mcap_zstd = true;
  uint64_t grid_points = 1;
  uint64_t runs = 1;
  bool has_distributions = false;
};

// Where a spec's names are looked up: the config folder (vehicle.json, ..., scenarios/) and the
// spec file's folder (a scenario given as a relative path is taken from there).
struct SpecContext {
  std::string config_dir;
  std::string spec_dir = ".";
  bool force = false;  // allow more than kMaxRunsWithoutForce runs
  bool names_only = false;  // the scenario must be a name (io::LoadRequest::names_only)
};

// Resolves the base config (defaults <- config files <- scenario <- controller <- set) and
// validates the whole spec. Throws ConfigError naming the spec field.
SweepSpec parse_spec(const Json& spec, const SpecContext& ctx);
// The same, from a spec already resolved (plan.json holds both): no files are read.
SweepSpec parse_spec_resolved(const Json& spec, const Json& base_doc, bool force);
// Reads and parses a spec file (ConfigError for a missing file or bad JSON).
Json read_spec_file(const std::string& path);

// One run of the sweep, ready to simulate.
struct RunPoint {
  uint64_t index = 0;
  uint64_t seed = 0;
  uint64_t grid_index = 0;
  uint64_t sample = 0;
  Json parameters;  // {name: value} in spec order (relative: the factor)
  Json doc;         // base_doc with the parameters applied
};
// Throws std::out_of_range for index >= runs. The doc may still fail config_from_json (a drawn
// value out of range): the run is then recorded as invalid.
RunPoint expand(const SweepSpec& spec, uint64_t index);
uint64_t run_seed(const SweepSpec& spec, uint64_t index);

// The value a dotted or bracketed path reaches in a JSON document, or null if it reaches none.
const Json* find_path(const Json& doc, const std::string& path);

}  // namespace auvtune::studies::sweep
