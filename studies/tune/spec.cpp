#include "spec.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "studies/analysis/analysis.hpp"
#include "studies/sweep/record.hpp"
#include "studies/sweep/results.hpp"

namespace auvtune::studies::tune {
namespace {

// The NLopt algorithms offered (issue 13): global with bounds, local derivative-free. Those that
// take inequality constraints natively get them; the others see a penalised objective.
const std::vector<std::string>& global_algorithms() {
  static const std::vector<std::string> v = {"GN_CRS2_LM", "GN_ISRES", "GN_ESCH", "GN_DIRECT_L",
                                             "none"};
  return v;
}
const std::vector<std::string>& local_algorithms() {
  static const std::vector<std::string> v = {"LN_BOBYQA", "LN_SBPLX", "LN_COBYLA",
                                             "LN_NELDERMEAD", "none"};
  return v;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string read_choice(const Json& j, const std::string& field,
                        const std::vector<std::string>& valid) {
  if (!j.is_string() || std::find(valid.begin(), valid.end(), j.get<std::string>()) == valid.end())
    fail(field, "= " + show(j) + " is not one of them; valid: " + joined(valid));
  return j.get<std::string>();
}

Aggregate read_aggregate(const Json& j, const std::string& field) {
  const std::string a = read_choice(j, field, {"mean", "median", "p95", "worst"});
  if (a == "mean") return Aggregate::kMean;
  if (a == "median") return Aggregate::kMedian;
  if (a == "p95") return Aggregate::kP95;
  return Aggregate::kWorst;
}

bool is_number_array(const Json& v) {
  return v.is_array() && !v.empty() &&
         std::all_of(v.begin(), v.end(), [](const Json& x) { return x.is_number(); });
}

TunedParameter read_parameter(const Json& j, const std::string& field, const Json& base_doc) {
  check_keys(j, field, {"path", "min", "max", "log", "per_axis", "start"});
  TunedParameter p;
  if (!j.contains("path") || !j["path"].is_string() || j["path"].get<std::string>().empty() ||
      j["path"].get<std::string>().find('=') != std::string::npos)
    fail(field + ".path", "= " + show(j.value("path", Json())) +
                              " is not a config path; valid: e.g. controllers.pid.kp");
  p.path = j["path"].get<std::string>();
  Json probe = base_doc;
  try {
    io::apply_set(probe, p.path + "=null");
  } catch (const ConfigError& e) {
    throw rephrase(e, field + ".path", " = " + show(j["path"]));
  }
  const Json& base = *sweep::find_path(base_doc, p.path);
  if (!base.is_number() && !is_number_array(base))
    fail(field + ".path", "= " + show(j["path"]) + " holds " + show(base) +
                              ", not a number or a list of numbers; valid: a numeric config value");
  p.width = base.is_number() ? 0 : base.size();
  for (const char* k : {"min", "max"})
    if (!j.contains(k)) fail(field + "." + k, "is missing; valid: the parameter's bounds");
  p.min = read_finite(j["min"], field + ".min");
  p.max = read_finite(j["max"], field + ".max");
  if (!(p.min < p.max))
    fail(field, "has min = " + show(j["min"]) + " not below max = " + show(j["max"]) +
                    "; valid: min < max");
  if (j.contains("log")) p.log = read_bool(j["log"], field + ".log");
  if (p.log && !(p.min > 0))
    fail(field + ".log", "= true needs min > 0 (min " + show(j["min"]) + ")");
  if (j.contains("per_axis")) p.per_axis = read_bool(j["per_axis"], field + ".per_axis");
  if (p.per_axis && p.width == 0)
    fail(field + ".per_axis", "= true, but " + p.path + " holds one number; valid: false");
  p.dims = p.per_axis ? p.width : 1;
  // The start: given, or the base config's value (its first component when one value stands for
  // all), clipped to the bounds.
  std::vector<double> start;
  if (j.contains("start")) {
    const Json& s = j["start"];
    if (s.is_number() && p.dims == 1) {
      start.push_back(read_finite(s, field + ".start"));
    } else if (s.is_array() && s.size() == p.dims) {
      for (size_t k = 0; k < s.size(); ++k)
        start.push_back(read_finite(s[k], join_index(field + ".start", k)));
    } else {
      fail(field + ".start", "= " + show(s) + " has not " + std::to_string(p.dims) +
                                 " numbers; valid: one value per tuned coordinate");
    }
    for (size_t k = 0; k < start.size(); ++k)
      if (start[k] < p.min || start[k] > p.max)
        fail(field + ".start", "= " + show(s) + " is out of range; valid: [" + show(j["min"]) +
                                   ", " + show(j["max"]) + "]");
  } else {
    for (size_t k = 0; k < p.dims; ++k) {
      const double b = base.is_number() ? base.get<double>() : base[k].get<double>();
      start.push_back(std::clamp(b, p.min, p.max));
    }
  }
  p.start = std::move(start);
  return p;
}

// "steps.KEY" / "pulses.KEY" with a reduction, or one metric of the sweep's names.
Quantity read_quantity(const Json& j, const std::string& field, const std::vector<ScenarioEntry>& sc,
                       std::initializer_list<const char*> extra_keys) {
  std::vector<const char*> keys = {"metric", "reduce", "penalty", "name"};
  keys.insert(keys.end(), extra_keys.begin(), extra_keys.end());
  check_keys(j, field, keys);
  Quantity q;
  if (!j.contains("metric") || !j["metric"].is_string())
    fail(field + ".metric", "= " + show(j.value("metric", Json())) +
                                " is not a metric name; valid: e.g. run.control_energy_N2m2s");
  q.metric = j["metric"].get<std::string>();
  if (j.contains("reduce")) {
    const std::string r = read_choice(j["reduce"], field + ".reduce", {"mean", "max", "sum"});
    q.reduce = r == "mean" ? Reduce::kMean : r == "max" ? Reduce::kMax : Reduce::kSum;
    if (q.metric.rfind("steps.", 0) == 0) {
      q.key = q.metric.substr(6);
    } else if (q.metric.rfind("pulses.", 0) == 0) {
      q.key = q.metric.substr(7);
      q.over_pulses = true;
    } else {
      fail(field + ".metric", "= " + show(j["metric"]) +
                                  " cannot be reduced; valid with reduce: steps.<segment key> "
                                  "(over the step segments) or pulses.<pulse key>");
    }
    q.label = r + "(" + q.metric + ")";
  } else {
    q.label = q.metric;
  }
  const auto& margins = analysis::kMarginMetrics;
  if (q.metric.rfind("analysis.", 0) == 0) {
    // The linear analysis's margins (studies/analysis): a number per run, not reducible.
    if (std::find(margins.begin(), margins.end(), q.metric) == margins.end() || q.reduce != Reduce::kNone) {
      std::string valid;
      for (const auto& m : margins) valid += (valid.empty() ? "" : ", ") + m;
      fail(field + ".metric", "= " + show(j["metric"]) + " is not a margin of the linear analysis (and takes no "
                                  "reduce); valid: " + valid);
    }
  }
  for (size_t s = 0; s < sc.size() && q.metric.rfind("analysis.", 0) != 0; ++s) {
    const Config cfg = io::config_from_json(sc[s].base_doc);
    std::string probe = q.metric;
    if (q.reduce != Reduce::kNone) {
      if (q.over_pulses && cfg.plant.disturbance.pulses.empty())
        fail(field + ".metric", "= " + show(j["metric"]) + " reduces over the pulses, and scenarios[" +
                                    std::to_string(s) + "] (" + sc[s].name +
                                    ") has none; valid: a scenario with plant.disturbance.pulses");
      probe = (q.over_pulses ? "plant.pulses[0]." : "segments[0].") + q.key;
    }
    if (const std::string why = sweep::check_metric_name(probe, cfg); !why.empty())
      fail(field + ".metric", "= " + show(j["metric"]) + " " + why + " (in scenarios[" +
                                  std::to_string(s) + "], " + sc[s].name + ")");
  }
  if (j.contains("penalty")) q.penalty = read_finite(j["penalty"], field + ".penalty");
  if (j.contains("name")) {
    if (!j["name"].is_string() || j["name"].get<std::string>().empty() ||
        j["name"].get<std::string>().size() > 100)
      fail(field + ".name", "= " + show(j["name"]) + " is not a name; valid: 1 to 100 characters");
    q.label = j["name"].get<std::string>();
  }
  return q;
}

std::vector<ScenarioEntry> read_scenarios(const Json& spec, const TuneContext& ctx,
                                          const std::string& controller) {
  if (!spec.contains("scenarios"))
    fail("scenarios", "is missing; valid: a list of scenario names, or of {\"name\", \"weight\"}");
  const Json& list = spec["scenarios"];
  if (!list.is_array() || list.empty() || list.size() > 32)
    fail("scenarios", "= " + show(list) + " is not a list of 1 to 32 scenarios");
  std::vector<ScenarioEntry> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string field = join_index("scenarios", i);
    ScenarioEntry e;
    const Json& item = list[i];
    Json name = item;
    if (item.is_object()) {
      check_keys(item, field, {"name", "weight"});
      if (!item.contains("name")) fail(field + ".name", "is missing; valid: a scenario name");
      name = item["name"];
      if (item.contains("weight")) {
        e.weight = read_finite(item["weight"], field + ".weight");
        if (!(e.weight > 0))
          fail(field + ".weight", "= " + show(item["weight"]) + " is out of range; valid: > 0");
      }
    }
    if (!name.is_string() || name.get<std::string>().empty())
      fail(item.is_object() ? field + ".name" : field,
           "= " + show(name) + " is not a scenario name; valid: e.g. paper-table4");
    e.name = name.get<std::string>();
    for (const auto& prev : out)
      if (prev.name == e.name) fail(field, "= " + show(name) + " is listed twice");
    const std::string nf = item.is_object() ? field + ".name" : field;
    e.load_as = resolve_scenario(e.name, ctx.spec_dir, ctx.names_only);
    e.base_doc = scenario_base_doc(e.name, nf, ctx.config_dir, ctx.spec_dir, ctx.names_only);
    if (spec.contains("set")) {
      const Json& set = spec["set"];
      if (!set.is_object())
        fail("set", "= " + show(set) + " is not an object; valid: {\"PATH\": VALUE, ...}");
      for (auto it = set.begin(); it != set.end(); ++it) {
        try {
          io::apply_set(e.base_doc, it.key() + "=" + it.value().dump());
        } catch (const ConfigError& err) {
          throw rephrase(err, "set." + it.key(), "");
        }
      }
    }
    e.base_doc["controller"] = controller;
    try {
      io::config_from_json(e.base_doc);
    } catch (const ConfigError& err) {
      throw rephrase(err, nf, " (its config with the spec's set and controller)");
    }
    out.push_back(std::move(e));
  }
  return out;
}

// The robust block, read by the sweep spec's own reader (its distributions, count and seed) on
// each scenario's base, with its fields named under "robust".
void read_robust(const Json& spec, TuneSpec& t) {
  Json sweep_spec = {{"name", t.name}, {"paired", true}, {"metrics", {"run.samples"}}};
  if (spec.contains("robust")) {
    const Json& r = spec["robust"];
    check_keys(r, "robust", {"parameters", "count", "seed", "aggregate"});
    for (const char* k : {"parameters", "count", "seed"})
      if (!r.contains(k))
        fail("robust." + std::string(k),
             "is missing; valid: {\"parameters\": [distributions], \"count\", \"seed\", "
             "\"aggregate\"}");
    t.draws = read_count(r["count"], "robust.count", 1, 10000);
    if (r.contains("aggregate")) t.aggregate = read_aggregate(r["aggregate"], "robust.aggregate");
    if (!r["parameters"].is_array() || r["parameters"].empty())
      fail("robust.parameters", "= " + show(r["parameters"]) + " is not a list of distributions");
    for (size_t i = 0; i < r["parameters"].size(); ++i)
      if (!r["parameters"][i].is_object() || !r["parameters"][i].contains("distribution"))
        fail(join_index("robust.parameters", i) + ".distribution",
             "is missing; valid: a distribution (the draws are the model error, not a grid)");
    sweep_spec["parameters"] = r["parameters"];
    sweep_spec["samples"] = r["count"];
    sweep_spec["seed"] = r["seed"];
    t.robust = true;
  }
  for (size_t s = 0; s < t.scenarios.size(); ++s) {
    ScenarioEntry& e = t.scenarios[s];
    try {
      e.draws = sweep::parse_spec_resolved(sweep_spec, e.base_doc, false);
    } catch (const ConfigError& err) {
      throw prefixed(err, "robust");
    }
    for (const auto& p : e.draws.parameters)
      for (const auto& path : p.paths)
        for (const auto& tp : t.parameters)
          if (io::config_paths_overlap(io::normalize_config_path(path),
                                       io::normalize_config_path(tp.path)))
            fail("robust.parameters", "draws " + path + ", which parameters tunes (" + tp.path +
                                          "); valid: model error on other paths");
    // Every draw must make a valid config (the same draws meet every candidate).
    for (uint64_t d = 0; d < e.draws.runs; ++d) {
      try {
        io::config_from_json(sweep::expand(e.draws, d).doc);
      } catch (const ConfigError& err) {
        fail("robust.parameters", "draw " + std::to_string(d) + " on scenarios[" +
                                      std::to_string(s) + "] (" + e.name +
                                      ") is not a valid config: " + err.what());
      }
    }
  }
}

void read_optimizer(const Json& spec, TuneSpec& t) {
  OptimizerSpec& o = t.optimizer;
  const bool constrained = !t.constraints.empty() || t.pareto.has_value();
  // Defaults that work untouched: a global search with bounds, then a local polish; with
  // constraints, the methods that take them.
  o.global = constrained ? "GN_ISRES" : "GN_CRS2_LM";
  // BOBYQA's quadratic model needs two coordinates at least; one gets the simplex method.
  o.local = constrained ? "LN_COBYLA" : t.dims < 2 ? "LN_SBPLX" : "LN_BOBYQA";
  if (!spec.contains("optimizer")) return;
  const Json& j = spec["optimizer"];
  check_keys(j, "optimizer", {"global", "local", "global_share", "budget", "starts", "seed",
                              "initial_step"});
  if (j.contains("global")) o.global = read_choice(j["global"], "optimizer.global", global_algorithms());
  if (j.contains("local")) o.local = read_choice(j["local"], "optimizer.local", local_algorithms());
  if (o.global == "none" && o.local == "none")
    fail("optimizer", "has global = local = none; valid: at least one method");
  if (j.contains("global_share")) {
    o.global_share = read_finite(j["global_share"], "optimizer.global_share");
    if (!(o.global_share > 0 && o.global_share < 1))
      fail("optimizer.global_share",
           "= " + show(j["global_share"]) + " is out of range; valid: (0, 1)");
  }
  if (j.contains("budget")) o.budget = read_count(j["budget"], "optimizer.budget", 4, 1000000);
  if (j.contains("starts")) o.starts = read_count(j["starts"], "optimizer.starts", 1, 64);
  if (j.contains("seed")) {
    if (!j["seed"].is_number_unsigned())
      fail("optimizer.seed", "= " + show(j["seed"]) + " is not a whole number; valid: [0, 2^64 - 1]");
    o.seed = j["seed"].get<uint64_t>();
  }
  if (j.contains("initial_step")) {
    o.initial_step = read_finite(j["initial_step"], "optimizer.initial_step");
    if (!(o.initial_step > 0 && o.initial_step <= 0.5))
      fail("optimizer.initial_step",
           "= " + show(j["initial_step"]) + " is out of range; valid: (0, 0.5] of each bound's width");
  }
  if (o.budget < 2 * o.starts)
    fail("optimizer.budget", "= " + std::to_string(o.budget) + " is too small for " +
                                 std::to_string(o.starts) + " starts; valid: at least 2 per start");
  if (o.local == "LN_BOBYQA" && t.dims < 2)
    fail("optimizer.local", "= LN_BOBYQA needs at least two coordinates (the spec tunes " +
                                std::to_string(t.dims) + "); valid: LN_SBPLX, LN_COBYLA");
}

size_t read_term_ref(const Json& j, const std::string& field, const std::vector<Term>& terms) {
  std::vector<std::string> labels;
  for (const auto& t : terms) labels.push_back(t.q.label);
  if (j.is_string()) {
    for (size_t k = 0; k < terms.size(); ++k)
      if (terms[k].q.label == j.get<std::string>()) return k;
  } else if (j.is_number_unsigned() && j.get<uint64_t>() < terms.size()) {
    return j.get<uint64_t>();
  }
  fail(field, "= " + show(j) + " is not an objective term; valid: " + joined(labels) +
                  " (or the term's index)");
}

}  // namespace

const char* to_string(Aggregate a) {
  switch (a) {
    case Aggregate::kMean: return "mean";
    case Aggregate::kMedian: return "median";
    case Aggregate::kP95: return "p95";
    case Aggregate::kWorst: return "worst";
  }
  return "?";
}

double aggregate(Aggregate a, std::vector<double> v, bool larger_is_worse) {
  if (v.empty()) return std::nan("");
  if (v.size() == 1) return v[0];
  switch (a) {
    case Aggregate::kMean: {
      double s = 0;
      for (double x : v) s += x;
      return s / static_cast<double>(v.size());
    }
    case Aggregate::kMedian:
      std::sort(v.begin(), v.end());
      return sweep::percentile(v, 0.5);
    case Aggregate::kP95:
      std::sort(v.begin(), v.end());
      return sweep::percentile(v, larger_is_worse ? 0.95 : 0.05);
    case Aggregate::kWorst:
      return larger_is_worse ? *std::max_element(v.begin(), v.end())
                             : *std::min_element(v.begin(), v.end());
  }
  return std::nan("");
}

std::vector<const Quantity*> TuneSpec::quantities() const {
  std::vector<const Quantity*> q;
  for (const auto& t : objective) q.push_back(&t.q);
  for (const auto& c : constraints) q.push_back(&c.q);
  return q;
}

TuneSpec parse_tune_spec(const Json& spec, const TuneContext& ctx) {
  check_keys(spec, "", {"name", "controller", "set", "parameters", "scenarios", "robust",
                        "objective", "constraints", "optimizer", "pareto"});
  TuneSpec t;
  t.source = spec;
  t.config_dir = ctx.config_dir;
  t.name = read_string(spec, "name", "tune");
  if (!spec.contains("controller"))
    fail("controller", "is missing; valid: pid, adaptive");
  t.controller = read_choice(spec["controller"], "controller", {"pid", "adaptive"});
  t.other_controller = t.controller == "pid" ? "adaptive" : "pid";
  t.scenarios = read_scenarios(spec, ctx, t.controller);

  if (!spec.contains("parameters") || !spec["parameters"].is_array() || spec["parameters"].empty())
    fail("parameters", "= " + show(spec.value("parameters", Json())) +
                           " is not a list of parameters to tune; valid: [{\"path\", \"min\", "
                           "\"max\"}, ...]");
  for (size_t i = 0; i < spec["parameters"].size(); ++i) {
    const std::string field = join_index("parameters", i);
    TunedParameter p = read_parameter(spec["parameters"][i], field, t.scenarios[0].base_doc);
    for (const auto& q : t.parameters)
      if (io::config_paths_overlap(io::normalize_config_path(q.path), io::normalize_config_path(p.path)))
        fail(field + ".path", "= " + show(p.path) + " overlaps " + q.path + ", tuned already");
    if (p.path.rfind("controllers.", 0) == 0 &&
        p.path.rfind("controllers." + t.controller + ".", 0) != 0 &&
        p.path.rfind("controllers.rate_hz", 0) != 0 && p.path.rfind("controllers.torque_limit", 0) != 0)
      fail(field + ".path", "= " + show(p.path) + " belongs to another controller than " +
                                t.controller + "; valid: controllers." + t.controller + ".*");
    t.dims += p.dims;
    t.parameters.push_back(std::move(p));
  }
  if (t.dims > 64) fail("parameters", "tune " + std::to_string(t.dims) + " coordinates; valid: at most 64");
  // Both ends of every bound must make a valid config on every scenario.
  for (size_t i = 0; i < t.parameters.size(); ++i)
    for (double end : {t.parameters[i].min, t.parameters[i].max}) {
      std::vector<double> unit(t.dims, 0.5);
      size_t off = 0;
      for (size_t k = 0; k < i; ++k) off += t.parameters[k].dims;
      for (size_t k = 0; k < t.parameters[i].dims; ++k) unit[off + k] = end == t.parameters[i].min ? 0.0 : 1.0;
      const Json values = parameter_values(t, unit);
      for (const auto& s : t.scenarios) {
        try {
          io::config_from_json(candidate_doc(s.base_doc, t, values));
        } catch (const ConfigError& e) {
          throw rephrase(e, join_index("parameters", i), " (at " + show(end) + ")");
        }
      }
    }

  read_robust(spec, t);

  if (!spec.contains("objective"))
    fail("objective", "is missing; valid: a list of terms {\"metric\", \"weight\", ...}");
  const Json& obj = spec["objective"];
  if (!obj.is_array() || obj.empty() || obj.size() > 16)
    fail("objective", "= " + show(obj) + " is not a list of 1 to 16 terms");
  for (size_t i = 0; i < obj.size(); ++i) {
    const std::string field = join_index("objective", i);
    Term term;
    term.q = read_quantity(obj[i], field, t.scenarios, {"weight"});
    if (obj[i].contains("weight")) {
      term.weight = read_finite(obj[i]["weight"], field + ".weight");
      if (!(term.weight > 0))
        fail(field + ".weight", "= " + show(obj[i]["weight"]) + " is out of range; valid: > 0");
    }
    for (const auto& other : t.objective)
      if (other.q.label == term.q.label)
        fail(field, "is named " + show(term.q.label) + " like another term; valid: give it a name");
    t.objective.push_back(std::move(term));
  }
  if (spec.contains("constraints")) {
    const Json& cs = spec["constraints"];
    if (!cs.is_array() || cs.size() > 16)
      fail("constraints", "= " + show(cs) + " is not a list of at most 16 limits");
    for (size_t i = 0; i < cs.size(); ++i) {
      const std::string field = join_index("constraints", i);
      Constraint c;
      c.q = read_quantity(cs[i], field, t.scenarios, {"max", "min", "aggregate"});
      if (cs[i].contains("max") == cs[i].contains("min"))
        fail(field, "needs exactly one of max and min; valid: {\"metric\", \"max\": LIMIT}");
      if (cs[i].contains("max")) c.max = read_finite(cs[i]["max"], field + ".max");
      if (cs[i].contains("min")) c.min = read_finite(cs[i]["min"], field + ".min");
      if (cs[i].contains("aggregate")) c.aggregate = read_aggregate(cs[i]["aggregate"], field + ".aggregate");
      t.constraints.push_back(std::move(c));
    }
  }
  if (spec.contains("pareto")) {
    const Json& p = spec["pareto"];
    check_keys(p, "pareto", {"minimise", "limit", "points"});
    for (const char* k : {"minimise", "limit", "points"})
      if (!p.contains(k))
        fail("pareto." + std::string(k),
             "is missing; valid: {\"minimise\": TERM, \"limit\": TERM, \"points\": N}");
    ParetoSpec ps;
    ps.minimise = read_term_ref(p["minimise"], "pareto.minimise", t.objective);
    ps.limit = read_term_ref(p["limit"], "pareto.limit", t.objective);
    if (ps.minimise == ps.limit)
      fail("pareto.limit", "is the term minimised; valid: another objective term");
    ps.points = read_count(p["points"], "pareto.points", 3, 50);
    t.pareto = ps;
  }
  read_optimizer(spec, t);
  return t;
}

Json parameter_values(const TuneSpec& spec, const std::vector<double>& unit_x) {
  Json out = Json::object();
  size_t off = 0;
  for (const auto& p : spec.parameters) {
    auto value = [&](double u) {
      u = std::clamp(u, 0.0, 1.0);
      if (u == 0.0) return p.min;  // the bounds exactly, not exp(log(min))
      if (u == 1.0) return p.max;
      return p.log ? std::exp(std::log(p.min) + u * (std::log(p.max) - std::log(p.min)))
                   : p.min + u * (p.max - p.min);
    };
    if (p.width == 0) {
      out[p.path] = value(unit_x[off]);
    } else {
      Json a = Json::array();
      for (size_t k = 0; k < p.width; ++k) a.push_back(value(unit_x[off + (p.per_axis ? k : 0)]));
      out[p.path] = a;
    }
    off += p.dims;
  }
  return out;
}

std::vector<double> unit_of_start(const TuneSpec& spec) {
  std::vector<double> u;
  for (const auto& p : spec.parameters)
    for (double v : p.start)
      u.push_back(p.log ? (std::log(v) - std::log(p.min)) / (std::log(p.max) - std::log(p.min))
                        : (v - p.min) / (p.max - p.min));
  return u;
}

std::vector<std::string> spec_sets(const TuneSpec& spec) {
  std::vector<std::string> out;
  if (spec.source.contains("set"))
    for (auto it = spec.source["set"].begin(); it != spec.source["set"].end(); ++it)
      out.push_back(it.key() + "=" + it.value().dump());
  return out;
}

std::vector<std::string> set_list(const TuneSpec& spec, const Json& values) {
  std::vector<std::string> out = spec_sets(spec);
  out.push_back("controller=\"" + spec.controller + "\"");
  for (const auto& p : spec.parameters) out.push_back(p.path + "=" + values[p.path].dump());
  return out;
}

Json candidate_doc(const Json& base_doc, const TuneSpec& spec, const Json& values) {
  Json doc = base_doc;
  for (const auto& p : spec.parameters) io::apply_set(doc, p.path + "=" + values[p.path].dump());
  return doc;
}

}  // namespace auvtune::studies::tune
