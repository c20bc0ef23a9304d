// One candidate's evaluation: every scenario x every Monte-Carlo draw run on the thread pool,
// each run's quantities read (spec.hpp), the draws aggregated, the objective and the constraints.
// A function of (spec, x) alone: the same candidate gives the same numbers in any order, with any
// number of threads.
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "runner.hpp"
#include "spec.hpp"
#include "studies/thread_pool.hpp"

namespace auvtune::studies::tune {

// Per quantity (spec.quantities() order), what one run gave before any penalty: empty where
// the metric has no value (a step not settled).
std::vector<std::optional<double>> run_quantities(const TuneSpec& spec, const RunResult& r,
                                                  const Config& cfg);

struct DrawResult {
  std::string status;  // ok | diverged | invalid (sweep/record.hpp)
  std::string error;
  std::vector<std::optional<double>> q;
};

struct ScenarioResult {
  std::vector<DrawResult> draws;
  std::optional<double> cost;                    // C(s); empty when not feasible
  std::vector<std::optional<double>> terms;      // each term aggregated over the draws
  std::vector<std::optional<double>> limits;     // each constraint's aggregated value
};

struct Evaluation {
  std::vector<double> x;  // the unit-box coordinates
  Json values;            // {path: value} as set in the config
  std::vector<ScenarioResult> scenarios;
  std::optional<double> objective;  // J; empty when a run diverged or a term has no value
  std::vector<std::optional<double>> terms;        // sum_s W_s * term aggregated
  std::vector<std::optional<double>> constraints;  // each constraint's worst over scenarios
  bool feasible = false;
  std::string why;  // what makes it infeasible
  double wall_s = 0.0;
};

// Thrown out of evaluate() when `cancel` is set mid-evaluation.
struct EvaluationAbandoned {};

// Fills everything from the draws' results (the runs' part is done by evaluate()).
void score(const TuneSpec& spec, Evaluation& e);

Evaluation evaluate(const TuneSpec& spec, const std::vector<double>& unit_x, ThreadPool& pool,
                    const std::atomic<bool>* cancel = nullptr);

// How far each constraint is outside its limit, relative to the limit's size (0 when met);
// the Pareto limit, if any, is one more.
double violation(const Constraint& c, double value);

Json to_json(const TuneSpec& spec, const Evaluation& e);
// Reads back what to_json wrote; empty if the line does not fit this spec.
std::optional<Evaluation> evaluation_from_json(const TuneSpec& spec, const Json& j);

}  // namespace auvtune::studies::tune
