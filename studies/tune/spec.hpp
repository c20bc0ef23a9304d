// A tune spec (config/tunes/README.md): which gains of which controller to tune within which
// bounds, on which scenarios with which weights, robust to which Monte-Carlo model error (a block
// in the sweep spec's syntax), to minimise which weighted metrics under which hard limits, with
// which NLopt algorithms and budget; optionally a Pareto front of two terms by the e-constraint
// method. Parsed and validated in one place: every refusal is a ConfigError naming the field.
//
// The cost of a candidate (issue 13):
//   run cost      c(s, d) = sum_t w_t * m_t(s, d)        (m_t a metric, penalty where it has none)
//   scenario cost C(s)    = aggregate over draws d of c(s, d)   (mean, median, p95 or worst)
//   objective     J       = sum_s W_s * C(s)
// A constraint is met when its metric, aggregated over the draws of every scenario (worst by
// default), is within its limit in every scenario. A run that diverges, or a metric with no value
// and no penalty, makes the candidate infeasible.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "studies/spec_fields.hpp"
#include "studies/sweep/spec.hpp"

namespace auvtune::studies::tune {

enum class Aggregate { kMean, kMedian, kP95, kWorst };
const char* to_string(Aggregate a);
// Over the values of one scenario's draws; `larger_is_worse` picks which end "worst" is.
double aggregate(Aggregate a, std::vector<double> values, bool larger_is_worse = true);

// How a quantity is read from one run: a single metric (sweep names: run.*, segments[K].*,
// steps.*, plant.*), or a segment key reduced over the step segments ("steps.KEY") or a pulse
// key over the disturbance pulses ("pulses.KEY").
enum class Reduce { kNone, kMean, kMax, kSum };
struct Quantity {
  std::string label;   // the name in outputs: metric, or "mean(steps.settling_2pct_s)"
  std::string metric;  // as given
  Reduce reduce = Reduce::kNone;
  std::string key;     // the segment or pulse key reduced over (reduce != kNone)
  bool over_pulses = false;
  std::optional<double> penalty;  // the value where there is none (a step not settled)
};

struct Term {
  Quantity q;
  double weight = 1.0;
};

struct Constraint {
  Quantity q;
  std::optional<double> max, min;
  Aggregate aggregate = Aggregate::kWorst;
  double limit() const { return max ? *max : *min; }
};

struct TunedParameter {
  std::string path;  // a config path `auvtune run --set` takes
  double min = 0.0, max = 0.0;
  bool log = false;
  bool per_axis = false;  // one value per component (three for the gains) or one for all
  size_t width = 0;       // numbers at the path: 0 for a scalar
  size_t dims = 1;        // optimiser coordinates: per_axis ? width : 1
  std::vector<double> start;  // per coordinate: the base value, clipped to [min, max]
};

struct ScenarioEntry {
  std::string name;
  std::string load_as;  // what io::LoadRequest::scenario takes: the name, or the resolved path
  double weight = 1.0;
  Json base_doc;                 // resolved config: defaults <- files <- scenario <- controller
  sweep::SweepSpec draws;        // the robust block's draws on this base (one run without one)
};

struct OptimizerSpec {
  std::string global;  // NLopt name, or "none"
  std::string local;   // NLopt name, or "none"
  double global_share = 0.6;  // of each start's budget, before the local polish
  uint64_t budget = 200;      // evaluations over all starts (per point of a Pareto front)
  uint64_t starts = 1;
  uint64_t seed = 0;
  double initial_step = 0.1;  // local methods' first step, in the unit box
};

struct ParetoSpec {
  size_t minimise = 0;  // index into objective
  size_t limit = 1;     // index into objective: bounded by a series of limits
  uint64_t points = 5;
};

struct TuneSpec {
  Json source;  // the spec as given
  std::string name;
  std::string controller;        // pid | adaptive
  std::string other_controller;  // the one compared against at the end
  std::vector<TunedParameter> parameters;
  size_t dims = 0;
  std::vector<ScenarioEntry> scenarios;
  bool robust = false;
  uint64_t draws = 1;
  Aggregate aggregate = Aggregate::kMean;
  std::vector<Term> objective;
  std::vector<Constraint> constraints;
  OptimizerSpec optimizer;
  std::optional<ParetoSpec> pareto;
  std::string config_dir;  // where the scenarios were read (for the final re-run)

  // Every quantity a run must report: the terms', then the constraints'.
  std::vector<const Quantity*> quantities() const;
};

struct TuneContext {
  std::string config_dir;
  std::string spec_dir = ".";
  bool names_only = false;  // scenarios by name only (the server)
};

TuneSpec parse_tune_spec(const Json& spec, const TuneContext& ctx);

// Coordinates in the unit box [0, 1]^dims (what NLopt sees) to parameter values and back.
Json parameter_values(const TuneSpec& spec, const std::vector<double>& unit_x);
std::vector<double> unit_of_start(const TuneSpec& spec);
// The spec's own `set` as `PATH=JSON` strings (what every scenario gets before anything else).
std::vector<std::string> spec_sets(const TuneSpec& spec);
// `PATH=JSON` strings for `auvtune run --set`: the spec's own set, controller=NAME, the values.
std::vector<std::string> set_list(const TuneSpec& spec, const Json& values);
// The base config of a scenario with the candidate's values applied.
Json candidate_doc(const Json& base_doc, const TuneSpec& spec, const Json& values);

}  // namespace auvtune::studies::tune
