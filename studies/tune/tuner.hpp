// `auvtune tune`: the optimisation. NLopt drives each task (a start, or a point of a Pareto
// front) in its own thread; each evaluation's runs go to one shared thread pool, so the cores are
// used twice over: within an evaluation (scenarios x draws) and across the tasks side by side.
//
// A task is: a global search with bounds on the unit box (global_share of its budget), then a
// local derivative-free polish from the task's best point. Start 0 begins at the spec's start
// (the config's gains); start k > 0 at a point drawn from the seed. NLopt's own random numbers
// are seeded per task (its generator is thread-local), so the evaluations are the same whatever
// --jobs is.
//
// The folder (resumable as a sweep's is):
//   DIR/plan.json          {"format", "name", "spec", "base_configs"}: a rerun must match it
//   DIR/evaluations.jsonl  one line per evaluation: {"task", "eval", "x", "parameters",
//                          "objective", "feasible", "why", "terms", "constraints",
//                          "scenarios": [{"name", "cost", "terms", "draws": [...]}], "wall_s"}
//   DIR/best.json          the best feasible candidate: objective, parameters, a --set list
//   DIR/convergence.csv    n, task, eval, objective, feasible, best so far
//   DIR/pareto.csv         with a Pareto block: one row per point of the front
// Resume: a task replays NLopt from its start; evaluation (task, eval) whose x equals the
// recorded one is taken from the file instead of being run, so a rerun after a kill -9 reaches
// the same result as an uninterrupted run.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "evaluate.hpp"

namespace auvtune::studies::tune {

inline constexpr const char* kPlanFile = "plan.json";
inline constexpr const char* kEvaluationsFile = "evaluations.jsonl";
inline constexpr const char* kBestFile = "best.json";
inline constexpr const char* kConvergenceFile = "convergence.csv";
inline constexpr const char* kParetoFile = "pareto.csv";
inline constexpr const char* kPlanFormat = "auvtune-tune/1";

struct EvalRecord {
  uint64_t task = 0, eval = 0;
  Evaluation e;
  bool reused = false;  // read back from the folder, not run now
};

struct TuneProgress {
  uint64_t done = 0;    // evaluations (run now or reused)
  uint64_t total = 0;   // the budget over all tasks
  uint64_t reused = 0;
  std::optional<double> best;  // the best feasible objective so far
  double elapsed_s = 0.0;
};

struct TuneOptions {
  int jobs = 0;  // pool threads; 0: usable cores
  std::function<void(const TuneProgress&)> on_progress;  // from the calling thread
  double progress_interval_s = 0.5;
  // Called (under a lock, from a task's thread) after each evaluation.
  std::function<void(const EvalRecord&)> on_evaluation;
  const std::atomic<bool>* cancel = nullptr;  // set: tasks stop at their next evaluation
};

struct ParetoPoint {
  uint64_t task = 0;
  std::optional<double> epsilon;  // the limit on the bounded term (none for the two anchors)
  std::optional<size_t> record;   // the run's best feasible evaluation within the point's limit
  bool dominated = false;
};

struct TuneResult {
  std::vector<EvalRecord> records;  // ordered by (eval, task): the tasks in lockstep
  std::optional<size_t> best;       // index into records
  std::optional<size_t> start;      // the first evaluation of task 0 (the start point)
  std::vector<ParetoPoint> pareto;
  uint64_t reused = 0;
  bool cancelled = false;
  double wall_s = 0.0;
  // The first position (1-based, in records' order) at which the best so far reached `target`.
  std::optional<uint64_t> evaluations_to(double target) const;
};

Json make_plan(const TuneSpec& spec);
// Creates `dir` and writes plan.json; a folder holding another plan is refused
// (ConfigError("--out")): the same spec resumes, another never mixes with old evaluations.
void prepare_dir(const std::filesystem::path& dir, const Json& plan);

// Runs (or resumes) the tune in `dir`, then writes best.json, convergence.csv and pareto.csv
// (not when cancelled: a rerun finishes it).
TuneResult run_tune(const TuneSpec& spec, const std::filesystem::path& dir,
                    const TuneOptions& options);

// The evaluations a folder holds, in file order (a torn or foreign line is skipped and sets
// `dropped`; `lines` gets each kept record's line).
std::vector<EvalRecord> read_evaluations(const TuneSpec& spec, const std::filesystem::path& dir,
                                         bool* dropped = nullptr, std::vector<std::string>* lines = nullptr);
// A folder's evaluations as run_tune orders them (by eval, then task), with the best and the
// start picked as run_tune picks them: what a server shows of a tune under way.
TuneResult read_tune_folder(const TuneSpec& spec, const std::filesystem::path& dir);
// The best feasible evaluation (for a Pareto run, the first anchor's) and the start.
void pick_best_and_start(const TuneSpec& spec, TuneResult& result);

// The files' contents, for the folder and for the server.
Json best_json(const TuneSpec& spec, const TuneResult& r);
std::string convergence_csv(const TuneResult& r);
std::string pareto_csv(const TuneSpec& spec, const TuneResult& r);

}  // namespace auvtune::studies::tune
