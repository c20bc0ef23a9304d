#include "evaluate.hpp"

#include <chrono>
#include <cmath>

#include "simulation.hpp"
#include "studies/analysis/analysis.hpp"
#include "studies/sweep/record.hpp"

namespace auvtune::studies::tune {
namespace {

std::optional<double> number_at(const Json& v) {
  if (v.is_number()) return v.get<double>();
  if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
  return std::nullopt;
}

std::optional<double> reduced(const Quantity& q, const RunResult& r, const Json& doc) {
  std::vector<double> v;
  if (q.over_pulses) {
    const Json& pulses = doc["plant"]["pulses"];
    for (const auto& p : pulses) {
      const auto x = number_at(p.value(q.key, Json()));
      if (!x && !q.penalty) return std::nullopt;
      v.push_back(x ? *x : *q.penalty);
    }
  } else {
    const Json& segs = doc["segments"];
    for (size_t k = 0; k < r.metrics.segments.size() && k < segs.size(); ++k) {
      if (!r.metrics.segments[k].any_axis_defined) continue;  // no step in this segment
      const auto x = number_at(segs[k].value(q.key, Json()));
      if (!x && !q.penalty) return std::nullopt;
      v.push_back(x ? *x : *q.penalty);
    }
  }
  if (v.empty()) return std::nullopt;
  double acc = q.reduce == Reduce::kMax ? v[0] : 0.0;
  for (double x : v) acc = q.reduce == Reduce::kMax ? std::max(acc, x) : acc + x;
  return q.reduce == Reduce::kMean ? acc / static_cast<double>(v.size()) : acc;
}

Json opt_json(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

Json labelled(const std::vector<const Quantity*>& qs, size_t from, size_t count,
              const std::vector<std::optional<double>>& v) {
  Json j = Json::object();
  for (size_t k = 0; k < count; ++k) j[qs[from + k]->label] = opt_json(v[k]);
  return j;
}

}  // namespace

std::vector<std::optional<double>> run_quantities(const TuneSpec& spec, const RunResult& r,
                                                  const Config& cfg) {
  const Json doc = sweep::metric_document(r, cfg);
  std::vector<std::optional<double>> out;
  // The margins of the run's config at level trim (issue 14), analysed once if some quantity asks.
  std::optional<analysis::AnalysisResult> linear;
  for (const Quantity* q : spec.quantities()) {
    if (q->metric.rfind("analysis.", 0) == 0) {
      if (!linear) {
        analysis::AnalysisSpec a;
        a.config = cfg;
        a.simulate = false;
        a.bode_points = 200;
        try {
          linear = analysis::analyze(a);
        } catch (const std::exception&) {
          out.push_back(q->penalty);  // no linearisation (the step fails there): no value
          continue;
        }
      }
      out.push_back(analysis::margin_metric(*linear, q->metric));
      continue;
    }
    if (q->reduce != Reduce::kNone) {
      out.push_back(reduced(*q, r, doc));
      continue;
    }
    const auto x = number_at(sweep::metric_value(doc, q->metric));
    out.push_back(x ? x : q->penalty);
  }
  return out;
}

double violation(const Constraint& c, double value) {
  const double scale = std::max(std::abs(c.limit()), 1e-9);
  const double over = c.max ? value - *c.max : *c.min - value;
  return over > 0 ? over / scale : 0.0;
}

void score(const TuneSpec& spec, Evaluation& e) {
  const size_t nt = spec.objective.size(), nc = spec.constraints.size();
  e.feasible = true;
  e.why.clear();
  auto infeasible = [&](const std::string& why) {
    if (e.feasible) e.why = why;
    e.feasible = false;
  };
  e.terms.assign(nt, 0.0);
  e.constraints.assign(nc, std::nullopt);
  double J = 0.0;
  bool has_J = true;
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    ScenarioResult& sr = e.scenarios[s];
    const std::string where = "scenarios[" + std::to_string(s) + "] (" + spec.scenarios[s].name + ")";
    std::vector<double> costs;
    std::vector<std::vector<double>> per_term(nt), per_limit(nc);
    bool ok = true;
    for (size_t d = 0; d < sr.draws.size(); ++d) {
      const DrawResult& dr = sr.draws[d];
      const std::string at = where + (sr.draws.size() > 1 ? " draw " + std::to_string(d) : "");
      if (dr.status != sweep::kStatusOk) {
        infeasible(at + " " + dr.status + (dr.error.empty() ? "" : ": " + dr.error));
        ok = false;
        continue;
      }
      double c = 0.0;
      for (size_t t = 0; t < nt; ++t) {
        if (!dr.q[t]) {
          infeasible(at + ": " + spec.objective[t].q.label +
                     " has no value (give the term a penalty)");
          ok = false;
          break;
        }
        c += spec.objective[t].weight * *dr.q[t];
        per_term[t].push_back(*dr.q[t]);
      }
      for (size_t k = 0; k < nc; ++k) {
        if (dr.q[nt + k]) {
          per_limit[k].push_back(*dr.q[nt + k]);
        } else {
          infeasible(at + ": " + spec.constraints[k].q.label + " has no value");
          ok = false;
        }
      }
      costs.push_back(c);
    }
    sr.cost.reset();
    sr.terms.assign(nt, std::nullopt);
    sr.limits.assign(nc, std::nullopt);
    if (ok) {
      sr.cost = aggregate(spec.aggregate, costs);
      for (size_t t = 0; t < nt; ++t) sr.terms[t] = aggregate(spec.aggregate, per_term[t]);
      for (size_t k = 0; k < nc; ++k) {
        const Constraint& c = spec.constraints[k];
        sr.limits[k] = aggregate(c.aggregate, per_limit[k], c.max.has_value());
      }
      J += spec.scenarios[s].weight * *sr.cost;
      for (size_t t = 0; t < nt; ++t)
        if (e.terms[t]) *e.terms[t] += spec.scenarios[s].weight * *sr.terms[t];
      for (size_t k = 0; k < nc; ++k) {
        const Constraint& c = spec.constraints[k];
        const double v = *sr.limits[k];
        if (!e.constraints[k] || (c.max ? v > *e.constraints[k] : v < *e.constraints[k]))
          e.constraints[k] = v;
      }
    } else {
      has_J = false;
      for (auto& t : e.terms) t.reset();
    }
  }
  e.objective = has_J ? std::optional<double>(J) : std::nullopt;
  if (!has_J) e.constraints.assign(nc, std::nullopt);
  for (size_t k = 0; k < nc && e.feasible; ++k)
    if (violation(spec.constraints[k], *e.constraints[k]) > 0)
      infeasible(spec.constraints[k].q.label + " = " + std::to_string(*e.constraints[k]) +
                 (spec.constraints[k].max ? " > max " : " < min ") +
                 std::to_string(spec.constraints[k].limit()));
}

Evaluation evaluate(const TuneSpec& spec, const std::vector<double>& unit_x, ThreadPool& pool,
                    const std::atomic<bool>* cancel) {
  const auto t0 = std::chrono::steady_clock::now();
  Evaluation e;
  e.x = unit_x;
  e.values = parameter_values(spec, unit_x);
  // The draws' specs on the candidate's base (the draws never touch a tuned path, spec.cpp).
  std::vector<sweep::SweepSpec> draws;
  struct Job {
    size_t s;
    uint64_t d;
  };
  std::vector<Job> jobs;
  e.scenarios.resize(spec.scenarios.size());
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    draws.push_back(spec.scenarios[s].draws);
    draws.back().base_doc = candidate_doc(spec.scenarios[s].base_doc, spec, e.values);
    e.scenarios[s].draws.resize(draws.back().runs);
    for (uint64_t d = 0; d < draws.back().runs; ++d) jobs.push_back({s, d});
  }
  std::atomic<bool> abandoned{false};
  pool.parallel_for(jobs.size(), [&](size_t i) {
    const Job& job = jobs[i];
    DrawResult& out = e.scenarios[job.s].draws[job.d];
    if (cancel && cancel->load()) {
      abandoned = true;
      return;
    }
    Config cfg;
    try {
      cfg = io::config_from_json(sweep::expand(draws[job.s], job.d).doc);
    } catch (const ConfigError& err) {
      out.status = sweep::kStatusInvalid;
      out.error = err.what();
      out.q.assign(spec.quantities().size(), std::nullopt);
      return;
    }
    Simulation sim(cfg);
    try {
      const RunResult r = run_to_end(sim, cancel ? SampleSink([&](const ControlSample&) {
                                       if (cancel->load(std::memory_order_relaxed))
                                         throw sweep::RunAbandoned{};
                                     })
                                                 : SampleSink{});
      out.status = r.fault ? sweep::kStatusDiverged : sweep::kStatusOk;
      if (r.fault) out.error = *r.fault;
      out.q = run_quantities(spec, r, cfg);
    } catch (const sweep::RunAbandoned&) {
      abandoned = true;
    }
  });
  if (abandoned) throw EvaluationAbandoned{};
  score(spec, e);
  e.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

Json to_json(const TuneSpec& spec, const Evaluation& e) {
  const auto qs = spec.quantities();
  const size_t nt = spec.objective.size(), nc = spec.constraints.size();
  Json j;
  j["x"] = e.x;
  j["parameters"] = e.values;
  j["objective"] = opt_json(e.objective);
  j["feasible"] = e.feasible;
  j["why"] = e.why.empty() ? Json(nullptr) : Json(e.why);
  j["terms"] = labelled(qs, 0, nt, e.terms);
  j["constraints"] = labelled(qs, nt, nc, e.constraints);
  Json scenarios = Json::array();
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    const ScenarioResult& sr = e.scenarios[s];
    Json draws = Json::array();
    for (const auto& d : sr.draws) {
      Json q = Json::object();
      for (size_t k = 0; k < qs.size(); ++k) q[qs[k]->label] = opt_json(d.q[k]);
      draws.push_back({{"status", d.status},
                       {"error", d.error.empty() ? Json(nullptr) : Json(d.error)},
                       {"metrics", q}});
    }
    scenarios.push_back({{"name", spec.scenarios[s].name},
                         {"cost", opt_json(sr.cost)},
                         {"terms", labelled(qs, 0, nt, sr.terms)},
                         {"constraints", labelled(qs, nt, nc, sr.limits)},
                         {"draws", draws}});
  }
  j["scenarios"] = scenarios;
  j["wall_s"] = e.wall_s;
  return j;
}

std::optional<Evaluation> evaluation_from_json(const TuneSpec& spec, const Json& j) {
  try {
    Evaluation e;
    if (!j.at("x").is_array() || j["x"].size() != spec.dims) return std::nullopt;
    for (const auto& v : j["x"]) e.x.push_back(v.get<double>());
    e.values = parameter_values(spec, e.x);
    if (e.values != j.at("parameters")) return std::nullopt;
    const auto qs = spec.quantities();
    const Json& scs = j.at("scenarios");
    if (!scs.is_array() || scs.size() != spec.scenarios.size()) return std::nullopt;
    e.scenarios.resize(spec.scenarios.size());
    for (size_t s = 0; s < scs.size(); ++s) {
      const Json& draws = scs[s].at("draws");
      if (!draws.is_array() || draws.size() != spec.scenarios[s].draws.runs) return std::nullopt;
      for (const auto& d : draws) {
        DrawResult dr;
        dr.status = d.at("status").get<std::string>();
        if (d.at("error").is_string()) dr.error = d["error"].get<std::string>();
        for (const Quantity* q : qs) dr.q.push_back(number_at(d.at("metrics").at(q->label)));
        e.scenarios[s].draws.push_back(std::move(dr));
      }
    }
    e.wall_s = j.value("wall_s", 0.0);
    score(spec, e);
    return e;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace auvtune::studies::tune
