#include "tuner.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "io/atomic_file.hpp"
#include "io/json_text.hpp"
#include "splitmix64.hpp"
#include "studies/line_log.hpp"
#include "studies/sweep/executor.hpp"

namespace auvtune::studies::tune {
namespace fs = std::filesystem;
namespace {

// What NLopt minimises where a candidate has no objective (a run diverged), and the step added
// to an infeasible one for the methods that take no constraints: far above any real cost.
constexpr double kNoObjective = 1e6;
constexpr double kInfeasibleStep = 1e3;

nlopt::algorithm algorithm_of(const std::string& name) {
  static const std::map<std::string, nlopt::algorithm> m = {
      {"GN_CRS2_LM", nlopt::GN_CRS2_LM}, {"GN_ISRES", nlopt::GN_ISRES},
      {"GN_ESCH", nlopt::GN_ESCH},       {"GN_DIRECT_L", nlopt::GN_DIRECT_L},
      {"LN_BOBYQA", nlopt::LN_BOBYQA},   {"LN_SBPLX", nlopt::LN_SBPLX},
      {"LN_COBYLA", nlopt::LN_COBYLA},   {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD}};
  return m.at(name);
}

bool takes_constraints(const std::string& name) { return name == "GN_ISRES" || name == "LN_COBYLA"; }

// What one task optimises: the objective J, or for a Pareto point one term under a limit on
// another.
struct TaskGoal {
  std::optional<size_t> term;     // minimise this term instead of J
  std::optional<size_t> bounded;  // with this term ...
  double epsilon = 0.0;           // ... at most this
};

struct Task {
  uint64_t id = 0;
  uint64_t budget = 0;
  std::vector<double> x0;
  TaskGoal goal;
};

std::optional<double> goal_value(const TaskGoal& g, const Evaluation& e) {
  return g.term ? e.terms[*g.term] : e.objective;
}

// Feasible for the task: the spec's constraints, and the Pareto limit.
bool goal_feasible(const TaskGoal& g, const Evaluation& e) {
  if (!e.feasible) return false;
  if (g.bounded) return e.terms[*g.bounded] && *e.terms[*g.bounded] <= g.epsilon;
  return true;
}

double bound_violation(const TaskGoal& g, const Evaluation& e) {
  if (!g.bounded) return 0.0;
  if (!e.terms[*g.bounded]) return 1.0;
  const double over = *e.terms[*g.bounded] - g.epsilon;
  return over > 0 ? over / std::max(std::abs(g.epsilon), 1e-9) : 0.0;
}

// The shared state of a tune while its tasks run.
class Run {
 public:
  Run(const TuneSpec& spec, const fs::path& dir, const TuneOptions& o)
      : spec_(spec),
        options_(o),
        pool_(o.jobs > 0 ? o.jobs : sweep::usable_cores()),
        log_(dir / kEvaluationsFile) {
    // The evaluations already in the folder; a torn or foreign line is dropped (its evaluation
    // runs again) and the file rewritten without it.
    bool dropped = false;
    std::vector<std::string> lines;
    std::vector<EvalRecord> recs = read_evaluations(spec_, dir, &dropped, &lines);
    bool rewrite = dropped;
    std::string kept;
    for (size_t i = 0; i < recs.size(); ++i) {
      if (cache_.count({recs[i].task, recs[i].eval})) {
        rewrite = true;
        continue;
      }
      kept += lines[i] + "\n";
      cache_.emplace(std::make_pair(recs[i].task, recs[i].eval), std::move(recs[i]));
    }
    if (rewrite) log_.rewrite(kept);
  }

  // Evaluation number `eval` of `task` at x: from the folder when recorded at that x, else run
  // and appended.
  const EvalRecord& evaluate_at(uint64_t task, uint64_t eval, const std::vector<double>& x) {
    {
      std::lock_guard lk(mu_);
      auto it = cache_.find({task, eval});
      if (it != cache_.end() && it->second.e.x == x) return add(it->second);
    }
    EvalRecord rec{task, eval, evaluate(spec_, x, pool_, options_.cancel), false};
    Json line = {{"task", task}, {"eval", eval}};
    line.update(to_json(spec_, rec.e));
    log_.append(line.dump(-1, ' ', false, Json::error_handler_t::replace));
    std::lock_guard lk(mu_);
    return add(rec);
  }

  bool cancelled() const { return options_.cancel && options_.cancel->load(); }

  TuneProgress progress(uint64_t total, double elapsed_s) {
    std::lock_guard lk(mu_);
    return {done_.size(), total, reused_, best_, elapsed_s};
  }
  std::vector<EvalRecord> records() {
    std::lock_guard lk(mu_);
    std::vector<EvalRecord> out;
    for (const auto& [key, rec] : done_) out.push_back(rec);
    return out;
  }
  uint64_t reused() const { return reused_; }

 private:
  const EvalRecord& add(const EvalRecord& rec) {
    auto [it, inserted] = done_.insert_or_assign({rec.eval, rec.task}, rec);
    if (rec.reused) ++reused_;
    if (rec.e.feasible && rec.e.objective && (!best_ || *rec.e.objective < *best_))
      best_ = rec.e.objective;
    if (options_.on_evaluation) options_.on_evaluation(it->second);
    return it->second;
  }

  const TuneSpec& spec_;
  const TuneOptions& options_;
  ThreadPool pool_;
  LineLog log_;
  std::mutex mu_;
  std::map<std::pair<uint64_t, uint64_t>, EvalRecord> cache_;  // (task, eval) from the folder
  std::map<std::pair<uint64_t, uint64_t>, EvalRecord> done_;   // (eval, task) of this run
  uint64_t reused_ = 0;
  std::optional<double> best_;
};

// One task: NLopt's global phase, then the local polish from the task's best point.
class TaskRunner {
 public:
  TaskRunner(const TuneSpec& spec, Run& run, Task task) : spec_(spec), run_(run), task_(std::move(task)) {}

  // The global phase, then the local polish from its best point, within the task's budget.
  void operator()() {
    nlopt::srand(splitmix64_at(spec_.optimizer.seed, task_.id));
    const OptimizerSpec& o = spec_.optimizer;
    std::vector<double> x = task_.x0;
    uint64_t global_budget = 0;
    if (o.global != "none")
      global_budget = o.local == "none" ? task_.budget
                                        : std::max<uint64_t>(1, static_cast<uint64_t>(
                                                                    std::floor(o.global_share * task_.budget)));
    if (global_budget > 0) {
      phase(o.global, global_budget, x);
      if (best_) x = evaluations_[*best_]->e.x;
    }
    const uint64_t used = next_eval_;
    if (o.local != "none" && used < task_.budget && !stopped_) phase(o.local, task_.budget - used, x);
  }

  std::optional<size_t> best() const { return best_; }
  const std::vector<const EvalRecord*>& evaluations() const { return evaluations_; }

 private:
  struct Call {
    TaskRunner* self;
    size_t constraint;  // for the constraint callbacks: spec constraint k, or the Pareto bound
  };

  void phase(const std::string& name, uint64_t budget, std::vector<double>& x) {
    const size_t n = spec_.dims;
    nlopt::opt opt(algorithm_of(name), static_cast<unsigned>(n));
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_maxeval(static_cast<int>(budget));
    native_constraints_ = takes_constraints(name);
    if (name[0] == 'L') {
      opt.set_initial_step(spec_.optimizer.initial_step);
      opt.set_xtol_rel(1e-6);
    } else if (name == "GN_CRS2_LM" || name == "GN_ISRES" || name == "GN_ESCH") {
      // NLopt's default populations (10 to 20 x (n + 1)) would spend a small budget on the
      // initial random sample alone; a quarter of the phase keeps generations for the search.
      const unsigned pop = static_cast<unsigned>(std::clamp<uint64_t>(budget / 4, n + 2, 20 * (n + 1)));
      opt.set_population(pop);
    }
    opt_ = &opt;
    opt.set_min_objective(&TaskRunner::objective, this);
    std::vector<Call> calls;
    if (native_constraints_) {
      const size_t nc = spec_.constraints.size() + (task_.goal.bounded ? 1 : 0);
      calls.reserve(nc);
      for (size_t k = 0; k < nc; ++k) calls.push_back({this, k});
      for (auto& c : calls) opt.add_inequality_constraint(&TaskRunner::constraint, &c, 0.0);
    }
    for (double& v : x) v = std::clamp(v, 0.0, 1.0);
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
      // the local method could not improve within rounding: its best is kept
    } catch (const nlopt::forced_stop&) {
      // cancelled, or the budget's end
    }
    opt_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

  const Evaluation* at(const std::vector<double>& x) {
    if (last_ && last_->e.x == x) return &last_->e;
    if (run_.cancelled()) return nullptr;
    try {
      last_ = &run_.evaluate_at(task_.id, next_eval_, x);
    } catch (const EvaluationAbandoned&) {
      return nullptr;
    } catch (...) {
      error_ = std::current_exception();
      return nullptr;
    }
    evaluations_.push_back(last_);
    const Evaluation& e = last_->e;
    if (goal_feasible(task_.goal, e) && goal_value(task_.goal, e) &&
        (!best_ || *goal_value(task_.goal, e) < *goal_value(task_.goal, evaluations_[*best_]->e)))
      best_ = next_eval_;
    ++next_eval_;
    return &e;
  }

  static double objective(unsigned n, const double* xp, double* grad, void* data) {
    (void)grad;  // derivative-free methods only
    auto* self = static_cast<TaskRunner*>(data);
    const std::vector<double> x(xp, xp + n);
    if (self->next_eval_ >= self->task_.budget && !(self->last_ && self->last_->e.x == x)) {
      self->stopped_ = true;
      self->opt_->force_stop();
      return HUGE_VAL;
    }
    const Evaluation* e = self->at(x);
    if (!e) {
      self->stopped_ = true;
      self->opt_->force_stop();
      return HUGE_VAL;
    }
    const std::optional<double> v = goal_value(self->task_.goal, *e);
    double f = v ? *v : kNoObjective;
    if (!self->native_constraints_ && !goal_feasible(self->task_.goal, *e)) {
      double over = bound_violation(self->task_.goal, *e);
      for (size_t k = 0; k < self->spec_.constraints.size(); ++k)
        over += e->constraints[k] ? violation(self->spec_.constraints[k], *e->constraints[k]) : 1.0;
      f += kInfeasibleStep * (1.0 + over);
    }
    return f;
  }

  static double constraint(unsigned n, const double* xp, double* grad, void* data) {
    (void)grad;
    auto* call = static_cast<Call*>(data);
    TaskRunner* self = call->self;
    const std::vector<double> x(xp, xp + n);
    // NLopt asks for the constraints where it has just evaluated the objective; anywhere else
    // the point is evaluated (at() keeps the last one).
    const Evaluation* e = self->at(x);
    if (!e) {
      self->stopped_ = true;
      self->opt_->force_stop();
      return 0.0;
    }
    const size_t k = call->constraint;
    if (k == self->spec_.constraints.size()) return bound_violation(self->task_.goal, *e);
    // Signed and relative to the limit's size, so that COBYLA sees how far inside it is too.
    const Constraint& c = self->spec_.constraints[k];
    if (!e->constraints[k]) return 1.0;
    const double scale = std::max(std::abs(c.limit()), 1e-9);
    return (c.max ? *e->constraints[k] - *c.max : *c.min - *e->constraints[k]) / scale;
  }

  const TuneSpec& spec_;
  Run& run_;
  Task task_;
  nlopt::opt* opt_ = nullptr;
  bool native_constraints_ = false;
  bool stopped_ = false;
  uint64_t next_eval_ = 0;
  const EvalRecord* last_ = nullptr;
  std::vector<const EvalRecord*> evaluations_;
  std::optional<size_t> best_;
  std::exception_ptr error_;
};

// Runs the tasks side by side; the calling thread reports progress meanwhile. best_x[k]: task
// k's best point for its goal, if it found a feasible one.
void run_tasks(const TuneSpec& spec, Run& run, std::vector<Task> tasks,
                                           const TuneOptions& o, uint64_t total,
                                           std::chrono::steady_clock::time_point t0,
                                           std::vector<std::optional<std::vector<double>>>& best_x) {
  std::vector<std::unique_ptr<TaskRunner>> runners;
  for (auto& t : tasks) runners.push_back(std::make_unique<TaskRunner>(spec, run, t));
  std::mutex mu;
  std::condition_variable cv;
  size_t finished = 0;
  std::exception_ptr error;
  std::vector<std::thread> threads;
  for (auto& r : runners)
    threads.emplace_back([&, runner = r.get()] {
      try {
        (*runner)();
      } catch (...) {
        std::lock_guard lk(mu);
        if (!error) error = std::current_exception();
      }
      std::lock_guard lk(mu);
      ++finished;
      cv.notify_all();
    });
  {
    std::unique_lock lk(mu);
    while (finished < runners.size()) {
      cv.wait_for(lk, std::chrono::duration<double>(o.progress_interval_s));
      if (o.on_progress) {
        lk.unlock();
        o.on_progress(run.progress(
            total, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
        lk.lock();
      }
    }
  }
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  best_x.clear();
  for (auto& r : runners)
    best_x.push_back(r->best() ? std::optional(r->evaluations()[*r->best()]->e.x) : std::nullopt);
}

std::vector<double> random_unit_point(uint64_t seed, size_t dims) {
  SplitMix64 rng(seed);
  std::vector<double> x(dims);
  for (double& v : x) v = rng.uniform01();
  return x;
}

std::optional<size_t> find_record(const std::vector<EvalRecord>& recs, uint64_t task,
                                  const std::vector<double>& x) {
  for (size_t i = 0; i < recs.size(); ++i)
    if (recs[i].task == task && recs[i].e.x == x) return i;
  return std::nullopt;
}

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string opt_cell(const std::optional<double>& v) { return v ? fmt(*v) : ""; }

}  // namespace

std::optional<uint64_t> TuneResult::evaluations_to(double target) const {
  for (size_t i = 0; i < records.size(); ++i) {
    const Evaluation& e = records[i].e;
    if (e.feasible && e.objective && *e.objective <= target) return i + 1;
  }
  return std::nullopt;
}

Json make_plan(const TuneSpec& spec) {
  Json bases = Json::array();
  for (const auto& s : spec.scenarios) bases.push_back(s.base_doc);
  return {{"format", kPlanFormat}, {"name", spec.name}, {"spec", spec.source}, {"base_configs", bases}};
}

void prepare_dir(const fs::path& dir, const Json& plan) {
  const fs::path file = dir / kPlanFile;
  if (fs::exists(file)) {
    const std::optional<Json> old = io::read_json_file(file);
    if (!old)
      throw ConfigError("--out", "usage error: --out " + dir.string() + " has an unreadable " + kPlanFile);
    std::string what;
    if (old->value("format", "") != kPlanFormat)
      what = "something other than a tune";
    else if (!old->contains("spec") || (*old)["spec"] != plan["spec"])
      what = "another tune spec";
    else if (!old->contains("base_configs") || (*old)["base_configs"] != plan["base_configs"])
      what = "the same spec on other base configs (config/ or a scenario changed)";
    if (!what.empty())
      throw ConfigError("--out", "usage error: --out " + dir.string() + " holds " + what +
                                     "; valid: a new folder, or the same spec to resume");
    return;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw ConfigError("--out", "usage error: --out " + dir.string() + " cannot be created: " + ec.message());
  io::write_file_atomic(file, plan.dump(2) + "\n");
}

TuneResult run_tune(const TuneSpec& spec, const fs::path& dir, const TuneOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  Run run(spec, dir, o);
  const OptimizerSpec& opt = spec.optimizer;
  const std::vector<double> start = unit_of_start(spec);
  TuneResult result;
  std::vector<std::optional<std::vector<double>>> best_x;
  if (!spec.pareto) {
    std::vector<Task> tasks;
    for (uint64_t k = 0; k < opt.starts; ++k) {
      Task t;
      t.id = k;
      t.budget = opt.budget / opt.starts + (k < opt.budget % opt.starts ? 1 : 0);
      t.x0 = k == 0 ? start : random_unit_point(splitmix64_at(opt.seed ^ 0x5eed5eedULL, k), spec.dims);
      tasks.push_back(std::move(t));
    }
    run_tasks(spec, run, std::move(tasks), o, opt.budget, t0, best_x);
  } else {
    // e-constraint front: the two anchors (each term minimised alone), then the points between,
    // each minimising the first term with the second at most a limit spaced evenly between the
    // anchors' values of it.
    const ParetoSpec& ps = *spec.pareto;
    const uint64_t total = opt.budget * ps.points;
    std::vector<Task> anchors(2);
    anchors[0].id = 0, anchors[0].goal.term = ps.minimise;
    anchors[1].id = 1, anchors[1].goal.term = ps.limit;
    for (auto& a : anchors) a.budget = opt.budget, a.x0 = start;
    run_tasks(spec, run, anchors, o, total, t0, best_x);
    const auto recs = run.records();
    std::optional<double> hi, lo;
    if (best_x[0] && best_x[1] && !run.cancelled()) {
      const auto i0 = find_record(recs, 0, *best_x[0]), i1 = find_record(recs, 1, *best_x[1]);
      hi = recs[*i0].e.terms[ps.limit];
      lo = recs[*i1].e.terms[ps.limit];
    }
    result.pareto.push_back({0, std::nullopt, std::nullopt, false});
    result.pareto.push_back({1, std::nullopt, std::nullopt, false});
    std::vector<std::optional<std::vector<double>>> anchor_x = best_x;
    if (hi && lo) {
      std::vector<Task> inner;
      for (uint64_t i = 1; i + 1 < ps.points; ++i) {
        Task t;
        t.id = 1 + i;
        t.budget = opt.budget;
        t.goal.term = ps.minimise;
        t.goal.bounded = ps.limit;
        t.goal.epsilon = *lo + (*hi - *lo) * static_cast<double>(i) / static_cast<double>(ps.points - 1);
        // From the anchor that minimised the bounded term: it meets every limit, so each point
        // starts feasible (the other anchor breaks them all).
        t.x0 = *anchor_x[1];
        result.pareto.push_back({t.id, t.goal.epsilon, std::nullopt, false});
        inner.push_back(std::move(t));
      }
      run_tasks(spec, run, inner, o, total, t0, best_x);
      best_x.insert(best_x.begin(), anchor_x.begin(), anchor_x.end());
    } else {
      best_x = anchor_x;
    }
  }
  result.records = run.records();
  result.reused = run.reused();
  result.cancelled = run.cancelled();
  pick_best_and_start(spec, result);
  if (spec.pareto) {
    // Each point of the front is the best evaluation of the whole run for its problem, whichever
    // task made it: a point's own search can end in a worse local optimum than gains another task
    // found within its limit, and every evaluation is a valid candidate. The front is then
    // monotone by construction.
    const size_t a = spec.pareto->minimise, b = spec.pareto->limit;
    for (auto& p : result.pareto) {
      const size_t goal = p.task == 1 ? b : a;  // anchor 1 minimises the bounded term alone
      for (size_t i = 0; i < result.records.size(); ++i) {
        const Evaluation& e = result.records[i].e;
        if (!e.feasible || !e.terms[a] || !e.terms[b]) continue;
        if (p.epsilon && *e.terms[b] > *p.epsilon) continue;
        const Evaluation* cur = p.record ? &result.records[*p.record].e : nullptr;
        if (!cur || *e.terms[goal] < *cur->terms[goal] ||
            (*e.terms[goal] == *cur->terms[goal] && *e.terms[goal == a ? b : a] < *cur->terms[goal == a ? b : a]))
          p.record = i;
      }
    }
  }
  if (spec.pareto) {
    const size_t a = spec.pareto->minimise, b = spec.pareto->limit;
    for (auto& p : result.pareto) {
      if (!p.record) continue;
      const Evaluation& e = result.records[*p.record].e;
      for (const auto& q : result.pareto) {
        if (!q.record || q.record == p.record) continue;
        const Evaluation& f = result.records[*q.record].e;
        if (*f.terms[a] <= *e.terms[a] && *f.terms[b] <= *e.terms[b] &&
            (*f.terms[a] < *e.terms[a] || *f.terms[b] < *e.terms[b]))
          p.dominated = true;
      }
    }
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!result.cancelled) {
    io::write_file_atomic(dir / kBestFile, best_json(spec, result).dump(2) + "\n");
    io::write_file_atomic(dir / kConvergenceFile, convergence_csv(result));
    if (spec.pareto) io::write_file_atomic(dir / kParetoFile, pareto_csv(spec, result));
  }
  return result;
}

std::vector<EvalRecord> read_evaluations(const TuneSpec& spec, const fs::path& dir, bool* dropped,
                                         std::vector<std::string>* lines) {
  const LinesRead back = read_lines(dir / kEvaluationsFile);
  if (dropped) *dropped = back.torn;
  std::vector<EvalRecord> out;
  for (const auto& line : back.lines) {
    try {
      const Json j = io::parse_json(line);
      if (auto e = evaluation_from_json(spec, j)) {
        out.push_back({j.at("task").get<uint64_t>(), j.at("eval").get<uint64_t>(), std::move(*e), true});
        if (lines) lines->push_back(line);
      } else if (dropped) {
        *dropped = true;
      }
    } catch (const std::exception&) {
      if (dropped) *dropped = true;  // a foreign line: its evaluation runs again
    }
  }
  return out;
}

void pick_best_and_start(const TuneSpec& spec, TuneResult& result) {
  result.best.reset();
  result.start.reset();
  for (size_t i = 0; i < result.records.size(); ++i) {
    const EvalRecord& r = result.records[i];
    if (r.task == 0 && r.eval == 0) result.start = i;
    if (!r.e.feasible || !r.e.objective) continue;
    if (spec.pareto && r.task != 0) continue;  // a Pareto run's best is its first anchor's
    if (!result.best || *r.e.objective < *result.records[*result.best].e.objective) result.best = i;
  }
}

TuneResult read_tune_folder(const TuneSpec& spec, const fs::path& dir) {
  std::map<std::pair<uint64_t, uint64_t>, EvalRecord> by_eval_task;
  for (auto& rec : read_evaluations(spec, dir)) {
    const auto key = std::make_pair(rec.eval, rec.task);
    by_eval_task.emplace(key, std::move(rec));
  }
  TuneResult r;
  for (auto& [key, rec] : by_eval_task) r.records.push_back(std::move(rec));
  r.reused = r.records.size();
  pick_best_and_start(spec, r);
  return r;
}

Json best_json(const TuneSpec& spec, const TuneResult& r) {
  auto candidate = [&](size_t i) {
    const EvalRecord& rec = r.records[i];
    Json j = to_json(spec, rec.e);
    j.erase("scenarios");
    j.erase("wall_s");
    j["task"] = rec.task;
    j["eval"] = rec.eval;
    j["position"] = i + 1;
    j["set"] = set_list(spec, rec.e.values);
    Json per = Json::array();
    for (size_t s = 0; s < spec.scenarios.size(); ++s) {
      const auto& sr = rec.e.scenarios[s];
      per.push_back({{"name", spec.scenarios[s].name},
                     {"scenario", spec.scenarios[s].load_as},
                     {"weight", spec.scenarios[s].weight},
                     {"cost", sr.cost ? Json(*sr.cost) : Json(nullptr)}});
    }
    j["scenarios"] = per;
    return j;
  };
  Json out;
  out["name"] = spec.name;
  out["controller"] = spec.controller;
  out["evaluations"] = r.records.size();
  out["feasible"] = r.best.has_value();
  if (r.best) {
    out.update(candidate(*r.best));
  } else {
    out["objective"] = nullptr;
    out["set"] = Json::array();
  }
  out["start"] = r.start ? candidate(*r.start) : Json(nullptr);
  return out;
}

std::string convergence_csv(const TuneResult& r) {
  std::string out = "n,task,eval,objective,feasible,best_so_far\n";
  std::optional<double> best;
  for (size_t i = 0; i < r.records.size(); ++i) {
    const Evaluation& e = r.records[i].e;
    if (e.feasible && e.objective && (!best || *e.objective < *best)) best = e.objective;
    out += std::to_string(i + 1) + "," + std::to_string(r.records[i].task) + "," +
           std::to_string(r.records[i].eval) + "," + opt_cell(e.objective) + "," +
           (e.feasible ? "1" : "0") + "," + opt_cell(best) + "\n";
  }
  return out;
}

std::string pareto_csv(const TuneSpec& spec, const TuneResult& r) {
  const size_t a = spec.pareto->minimise, b = spec.pareto->limit;
  std::string out = "point,task,epsilon," + spec.objective[a].q.label + "," +
                    spec.objective[b].q.label + ",objective,non_dominated";
  for (const auto& p : spec.parameters) {
    if (p.width == 0)
      out.append(",").append(p.path);
    else
      for (size_t k = 0; k < p.width; ++k)
        out.append(",").append(p.path).append("[").append(std::to_string(k)).append("]");
  }
  out += "\n";
  // In order of the bounded term: the front from one anchor to the other.
  std::vector<const ParetoPoint*> pts;
  for (const auto& p : r.pareto)
    if (p.record) pts.push_back(&p);
  std::sort(pts.begin(), pts.end(), [&](const ParetoPoint* x, const ParetoPoint* y) {
    return *r.records[*x->record].e.terms[b] < *r.records[*y->record].e.terms[b];
  });
  for (size_t i = 0; i < pts.size(); ++i) {
    const Evaluation& e = r.records[*pts[i]->record].e;
    out += std::to_string(i) + "," + std::to_string(pts[i]->task) + "," + opt_cell(pts[i]->epsilon) +
           "," + opt_cell(e.terms[a]) + "," + opt_cell(e.terms[b]) + "," + opt_cell(e.objective) +
           "," + (pts[i]->dominated ? "0" : "1");
    for (const auto& p : spec.parameters) {
      const Json& v = e.values[p.path];
      if (v.is_number())
        out.append(",").append(fmt(v.get<double>()));
      else
        for (const auto& c : v) out.append(",").append(fmt(c.get<double>()));
    }
    out += "\n";
  }
  return out;
}

}  // namespace auvtune::studies::tune
