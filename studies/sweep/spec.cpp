#include "spec.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "io/json_text.hpp"
#include "random.hpp"
#include "record.hpp"
#include "studies/spec_fields.hpp"

namespace auvtune::studies::sweep {
namespace {

namespace fs = std::filesystem;

// The value at a config path that apply_set has already accepted.
const Json& value_at(const Json& doc, const std::string& path) { return *find_path(doc, path); }

bool is_number_array(const Json& v) {
  return v.is_array() && !v.empty() &&
         std::all_of(v.begin(), v.end(), [](const Json& x) { return x.is_number(); });
}

void set_value(Json& doc, const Parameter& p, size_t j, const Json& value) {
  if (p.broadcast[j] && value.is_number()) {
    Json a = Json::array();
    for (size_t k = 0; k < p.base[j].size(); ++k) a.push_back(value);
    io::apply_set(doc, p.paths[j] + "=" + a.dump());
  } else {
    io::apply_set(doc, p.paths[j] + "=" + value.dump());
  }
}

// The value each path gets for a parameter value: relative draws are factors of the base value.
Json path_value(const Parameter& p, size_t j, const Json& value) {
  if (!p.distribution || p.distribution->kind != DistributionKind::kRelative) return value;
  if (value.is_number()) return p.base[j].get<double>() * value.get<double>();
  Json a = Json::array();
  for (size_t k = 0; k < value.size(); ++k)
    a.push_back(p.base[j][k].get<double>() * value[k].get<double>());
  return a;
}

void apply_parameter(Json& doc, const Parameter& p, const Json& value) {
  for (size_t j = 0; j < p.paths.size(); ++j) set_value(doc, p, j, path_value(p, j, value));
}

// One value (grid value, or a distribution's extreme) on the base must give a valid config.
void check_value(const Json& base_doc, const Parameter& p, const Json& value,
                 const std::string& field, const std::string& what) {
  Json doc = base_doc;
  try {
    apply_parameter(doc, p, value);
    io::config_from_json(doc);
  } catch (const ConfigError& e) {
    throw rephrase(e, field, " (" + what + ")");
  }
}

Json filled(size_t width, double x) {
  if (width == 0) return x;
  Json a = Json::array();
  for (size_t k = 0; k < width; ++k) a.push_back(x);
  return a;
}

std::vector<Json> expand_range(const Json& r, const std::string& field) {
  check_keys(r, field, {"from", "to", "count", "scale"});
  for (const char* k : {"from", "to", "count"})
    if (!r.contains(k)) fail(field + "." + k, "is missing; valid: {\"from\", \"to\", \"count\"}");
  const double from = read_finite(r["from"], field + ".from");
  const double to = read_finite(r["to"], field + ".to");
  const uint64_t count = read_count(r["count"], field + ".count", 1, kMaxRunsWithoutForce);
  bool log = false;
  if (r.contains("scale")) {
    const Json& s = r["scale"];
    if (s != "linear" && s != "log")
      fail(field + ".scale", "= " + show(s) + " is not a scale; valid: linear, log");
    log = s == "log";
  }
  if (count > 1 && from == to)
    fail(field, "from = to = " + show(r["from"]) + " with count " + std::to_string(count) +
                    " is an empty range (the same value " + std::to_string(count) +
                    " times); valid: from != to, or count 1");
  if (log && !(from > 0 && to > 0))
    fail(field + ".scale", "= log needs from > 0 and to > 0 (from " + show(r["from"]) + ", to " +
                               show(r["to"]) + ")");
  std::vector<Json> values;
  values.reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    double x;
    if (i == 0 || count == 1)
      x = from;
    else if (i + 1 == count)
      x = to;  // the end point exactly, not from + n dx
    else if (log)
      x = from * std::pow(to / from, static_cast<double>(i) / (count - 1));
    else
      x = from + (to - from) * (static_cast<double>(i) / (count - 1));
    values.emplace_back(x);
  }
  return values;
}

Distribution read_distribution(const Json& d, const std::string& field) {
  if (!d.is_object() || !d.contains("kind"))
    fail(field + ".kind", "is missing; valid: uniform, normal, relative");
  const Json& kind = d["kind"];
  Distribution out;
  if (kind == "uniform") {
    check_keys(d, field, {"kind", "min", "max"});
    for (const char* k : {"min", "max"})
      if (!d.contains(k))
        fail(field + "." + k, "is missing; valid: {\"kind\": \"uniform\", \"min\", \"max\"}");
    out.kind = DistributionKind::kUniform;
    out.min = read_finite(d["min"], field + ".min");
    out.max = read_finite(d["max"], field + ".max");
    if (!(out.min < out.max))
      fail(field, "has min = " + show(d["min"]) + " not below max = " + show(d["max"]) +
                      "; valid: min < max (an empty range)");
  } else if (kind == "normal") {
    check_keys(d, field, {"kind", "mean", "sd", "min", "max"});
    for (const char* k : {"mean", "sd"})
      if (!d.contains(k))
        fail(field + "." + k, "is missing; valid: {\"kind\": \"normal\", \"mean\", \"sd\"}");
    out.kind = DistributionKind::kNormal;
    out.mean = read_finite(d["mean"], field + ".mean");
    out.sd = read_finite(d["sd"], field + ".sd");
    if (!(out.sd > 0)) fail(field + ".sd", "= " + show(d["sd"]) + " is out of range; valid: > 0");
    out.min = -std::numeric_limits<double>::infinity();
    out.max = std::numeric_limits<double>::infinity();
    if (d.contains("min")) out.min = read_finite(d["min"], field + ".min"), out.truncated = true;
    if (d.contains("max")) out.max = read_finite(d["max"], field + ".max"), out.truncated = true;
    if (!(out.min < out.max))
      fail(field, "has min not below max; valid: min < max (an empty range)");
    // Redrawing outside [min, max] must end: keep the window within 5 sd of the mean.
    if (out.max < out.mean - 5 * out.sd || out.min > out.mean + 5 * out.sd)
      fail(field,
           "has [min, max] more than 5 sd from the mean; valid: a window the normal reaches");
  } else if (kind == "relative") {
    check_keys(d, field, {"kind", "percent"});
    if (!d.contains("percent"))
      fail(field + ".percent", "is missing; valid: {\"kind\": \"relative\", \"percent\": P}");
    out.kind = DistributionKind::kRelative;
    const double pct = read_finite(d["percent"], field + ".percent");
    if (!(pct > 0 && pct < 100))
      fail(field + ".percent", "= " + show(d["percent"]) + " is out of range; valid: (0, 100) %");
    out.fraction = pct / 100.0;
  } else {
    fail(field + ".kind",
         "= " + show(kind) + " is not a distribution; valid: uniform, normal, relative");
  }
  return out;
}

double draw_one(const Distribution& d, SplitMix64& rng) {
  switch (d.kind) {
    case DistributionKind::kUniform:
      return d.min + (d.max - d.min) * rng.uniform01();
    case DistributionKind::kRelative:
      return 1.0 + d.fraction * (2.0 * rng.uniform01() - 1.0);
    case DistributionKind::kNormal:
      // Truncation by redrawing; the window is within 5 sd of the mean (checked at parse), so
      // 10000 tries fail with probability below 1e-20, and then the bound is taken.
      for (int i = 0; i < 10000; ++i) {
        const double x = d.mean + d.sd * rng.normal();
        if (x >= d.min && x <= d.max) return x;
      }
      return std::clamp(d.mean, d.min, d.max);
  }
  return 0.0;
}

std::vector<std::string> columns_for(const Parameter& p) {
  auto indexed = [&](size_t n) {
    std::vector<std::string> c;
    for (size_t k = 0; k < n; ++k) c.push_back(p.name + "[" + std::to_string(k) + "]");
    return c;
  };
  if (p.distribution) return p.width == 0 ? std::vector<std::string>{p.name} : indexed(p.width);
  // Arrays of scalars, all the same length, get a column per component.
  const Json& first = p.values.front();
  const bool same_arrays =
      first.is_array() && !first.empty() &&
      std::all_of(p.values.begin(), p.values.end(), [&](const Json& v) {
        return v.is_array() && v.size() == first.size() &&
               std::all_of(v.begin(), v.end(), [](const Json& x) { return x.is_primitive(); });
      });
  return same_arrays ? indexed(first.size()) : std::vector<std::string>{p.name};
}

Parameter read_parameter(const Json& j, const std::string& field, const Json& base_doc) {
  check_keys(j, field, {"path", "values", "range", "distribution", "paths", "name"});
  Parameter p;
  if (j.contains("path") == j.contains("paths"))
    fail(field, "needs exactly one of path and paths; valid: \"path\": \"controllers.pid.kp\"");
  if (j.contains("path")) {
    if (!j["path"].is_string() || j["path"].get<std::string>().empty())
      fail(field + ".path",
           "= " + show(j["path"]) + " is not a config path; valid: e.g. controllers.pid.kp");
    p.paths.push_back(j["path"].get<std::string>());
  } else {
    const Json& ps = j["paths"];
    if (!ps.is_array() || ps.empty())
      fail(field + ".paths", "= " + show(ps) + " is not a non-empty list of config paths");
    for (size_t i = 0; i < ps.size(); ++i) {
      if (!ps[i].is_string() || ps[i].get<std::string>().empty())
        fail(join_index(field + ".paths", i), "= " + show(ps[i]) + " is not a config path");
      p.paths.push_back(ps[i].get<std::string>());
    }
  }
  // Each path must exist: apply_set walks it and names the nearest key when it does not.
  for (size_t i = 0; i < p.paths.size(); ++i) {
    const std::string pf = j.contains("path") ? field + ".path" : join_index(field + ".paths", i);
    if (p.paths[i].find('=') != std::string::npos)
      fail(pf, "= " + show(p.paths[i]) + " is not a config path (it holds '=')");
    Json probe = base_doc;
    try {
      io::apply_set(probe, p.paths[i] + "=null");
    } catch (const ConfigError& e) {
      throw rephrase(e, pf, " = " + show(p.paths[i]));
    }
    const Json& base = value_at(base_doc, p.paths[i]);
    p.base.push_back(base);
    p.broadcast.push_back(is_number_array(base));
  }
  if (j.contains("name")) {
    if (!j["name"].is_string() || j["name"].get<std::string>().empty() ||
        j["name"].get<std::string>().size() > 100)
      fail(field + ".name", "= " + show(j["name"]) + " is not a name; valid: 1 to 100 characters");
    p.name = j["name"].get<std::string>();
  } else {
    p.name = p.paths.front();
  }

  const int kinds = j.contains("values") + j.contains("range") + j.contains("distribution");
  if (kinds != 1) fail(field, "needs exactly one of values, range and distribution");
  if (j.contains("values")) {
    const Json& v = j["values"];
    if (!v.is_array()) fail(field + ".values", "= " + show(v) + " is not a list of values");
    if (v.empty()) fail(field + ".values", "= [] is empty; valid: at least one value");
    p.values.assign(v.begin(), v.end());
    for (size_t i = 0; i < p.values.size(); ++i)
      check_value(base_doc, p, p.values[i], join_index(field + ".values", i),
                  "= " + show(p.values[i]));
  } else if (j.contains("range")) {
    p.values = expand_range(j["range"], field + ".range");
    for (size_t i = 0; i < p.values.size(); ++i)
      check_value(base_doc, p, p.values[i], field + ".range",
                  "value " + std::to_string(i) + " = " + show(p.values[i]));
  } else {
    const std::string df = field + ".distribution";
    p.distribution = read_distribution(j["distribution"], df);
    // Draws are numbers: the target is a number or an array of numbers, the same shape at every
    // path, and one number is drawn per component.
    for (size_t i = 0; i < p.paths.size(); ++i) {
      const Json& b = p.base[i];
      if (!b.is_number() && !is_number_array(b))
        fail(df, "needs a numeric target; " + p.paths[i] + " = " + show(b) + " is not a number");
      const size_t w = b.is_number() ? 0 : b.size();
      if (p.distribution->kind == DistributionKind::kRelative &&
          (b.is_number() ? b.get<double>() == 0.0
                         : std::any_of(b.begin(), b.end(), [](const Json& x) { return x == 0.0; })))
        fail(df, "is relative to " + p.paths[i] + " = " + show(b) +
                     ", and a share of 0 is always 0; valid: a non-zero base, or a uniform or "
                     "normal distribution");
      if (i == 0)
        p.width = w;
      else if (w != p.width)
        fail(df, "needs targets of one shape; " + p.paths[i] + " = " + show(b) + " differs from " +
                     p.paths[0] + " = " + show(p.base[0]));
      p.broadcast[i] = false;
    }
    const Distribution& d = *p.distribution;
    std::vector<std::pair<double, std::string>> extremes;
    switch (d.kind) {
      case DistributionKind::kUniform:
        extremes = {{d.min, "min"}, {d.max, "max"}};
        break;
      case DistributionKind::kRelative:
        extremes = {{1 - d.fraction, "-" + show(100 * d.fraction) + " %"},
                    {1 + d.fraction, "+" + show(100 * d.fraction) + " %"}};
        break;
      case DistributionKind::kNormal:
        extremes = {{d.mean, "mean"}};
        if (std::isfinite(d.min)) extremes.push_back({d.min, "min"});
        if (std::isfinite(d.max)) extremes.push_back({d.max, "max"});
        break;
    }
    for (const auto& [x, what] : extremes)
      check_value(base_doc, p, filled(p.width, x), df, "at " + what);
  }
  p.columns = columns_for(p);
  return p;
}

std::vector<std::string> default_metrics() {
  return {"steps.settled_2pct",        "steps.settling_2pct_s.max", "steps.settling_2pct_s.mean",
          "steps.settling_5pct_s.max", "steps.overshoot_pct.max",   "run.geodesic_iae_deg_s",
          "run.control_energy_N2m2s",  "run.peak_torque_Nm",        "run.saturated_share",
          "run.max_error_deg"};
}

RankKey read_rank_key(const Json& j, const std::string& field,
                      const std::vector<std::string>& metrics) {
  RankKey k;
  Json metric;
  if (j.is_string()) {
    metric = j;
  } else {
    check_keys(j, field, {"metric", "order"});
    if (!j.contains("metric")) fail(field + ".metric", "is missing");
    metric = j["metric"];
    if (j.contains("order")) {
      if (j["order"] != "min" && j["order"] != "max")
        fail(field + ".order", "= " + show(j["order"]) + " is not an order; valid: min, max");
      k.descending = j["order"] == "max";
    }
  }
  const std::string mf = j.is_string() ? field : field + ".metric";
  if (!metric.is_string() ||
      std::find(metrics.begin(), metrics.end(), metric.get<std::string>()) == metrics.end())
    fail(mf,
         "= " + show(metric) + " is not one of the kept metrics; valid: a name listed in metrics");
  k.metric = metric.get<std::string>();
  return k;
}



}  // namespace

const Json* find_path(const Json& doc, const std::string& name) {
  const std::string p = io::normalize_config_path(name);
  const Json* node = &doc;
  size_t start = 0;
  while (start <= p.size()) {
    const size_t dot = std::min(p.find('.', start), p.size());
    const std::string key = p.substr(start, dot - start);
    if (node->is_object()) {
      auto it = node->find(key);
      if (it == node->end()) return nullptr;
      node = &*it;
    } else if (node->is_array()) {
      if (key.empty() || key.size() > 6 || key.find_first_not_of("0123456789") != std::string::npos)
        return nullptr;
      const size_t i = std::stoul(key);
      if (i >= node->size()) return nullptr;
      node = &(*node)[i];
    } else {
      return nullptr;
    }
    start = dot + 1;
  }
  return node;
}

Json read_spec_file(const std::string& path) {
  std::optional<Json> spec;
  try {
    if (fs::is_regular_file(path)) spec = io::parse_json_file(path);
  } catch (const io::JsonTextError& e) {
    throw ConfigError("SPEC", "spec error: " + path + " is not valid JSON: " + e.what());
  }
  if (!spec) throw ConfigError("SPEC", "spec error: " + path + " is not a readable file");
  return *spec;
}

SweepSpec parse_spec(const Json& spec, const SpecContext& ctx) {
  check_keys(spec, "",
             {"name", "scenario", "controller", "set", "parameters", "samples", "seed", "paired",
              "metrics", "rank_by", "top", "timeseries", "mcap"});
  Json doc = scenario_base_doc(read_string(spec, "scenario", "paper-table4"), "scenario",
                               ctx.config_dir, ctx.spec_dir, ctx.names_only);
  if (spec.contains("set")) {
    const Json& set = spec["set"];
    if (!set.is_object())
      fail("set", "= " + show(set) + " is not an object; valid: {\"PATH\": VALUE, ...}");
    for (auto it = set.begin(); it != set.end(); ++it) {
      const std::string field = "set." + it.key();
      if (it.key().empty() || it.key().find('=') != std::string::npos)
        fail(field, "is not a config path; valid: e.g. controllers.pid.kp");
      try {
        io::apply_set(doc, it.key() + "=" + it.value().dump());
      } catch (const ConfigError& e) {
        throw rephrase(e, field, "");
      }
    }
  }
  if (spec.contains("controller")) {
    const Json& c = spec["controller"];
    if (c != "pid" && c != "adaptive")
      fail("controller", "= " + show(c) + " is not a controller; valid: pid, adaptive");
    doc["controller"] = c;
  }
  try {
    io::config_from_json(doc);
  } catch (const ConfigError& e) {
    // A value "set" put there is that entry's fault; anything else (the scenario file, or a
    // cross-field check) is the base config's.
    const std::string f = io::normalize_config_path(e.field());
    if (spec.contains("set") && spec["set"].is_object())
      for (auto it = spec["set"].begin(); it != spec["set"].end(); ++it)
        if (io::config_paths_overlap(f, io::normalize_config_path(it.key()))) throw rephrase(e, "set." + it.key(), "");
    throw rephrase(e, "scenario", " (the base config: scenario, set, controller)");
  }
  return parse_spec_resolved(spec, doc, ctx.force);
}

SweepSpec parse_spec_resolved(const Json& spec, const Json& base_doc, bool force) {
  check_keys(spec, "",
             {"name", "scenario", "controller", "set", "parameters", "samples", "seed", "paired",
              "metrics", "rank_by", "top", "timeseries", "mcap"});
  SweepSpec s;
  s.source = spec;
  s.base_doc = base_doc;
  s.name = read_string(spec, "name", "sweep");

  if (spec.contains("parameters")) {
    const Json& ps = spec["parameters"];
    if (!ps.is_array()) fail("parameters", "= " + show(ps) + " is not a list of parameters");
    for (size_t i = 0; i < ps.size(); ++i) {
      const std::string field = join_index("parameters", i);
      Parameter p = read_parameter(ps[i], field, base_doc);
      for (size_t q = 0; q < s.parameters.size(); ++q) {
        for (const auto& a : p.paths)
          for (const auto& b : s.parameters[q].paths)
            if (io::config_paths_overlap(io::normalize_config_path(a), io::normalize_config_path(b)))
              fail(field, "sets " + a + ", which parameters[" + std::to_string(q) + "] sets too (" +
                              b + ")");
        if (p.name == s.parameters[q].name)
          fail(field + ".name",
               "= " + show(p.name) + " is the name of parameters[" + std::to_string(q) + "] too");
      }
      s.parameters.push_back(std::move(p));
    }
  }
  for (const auto& p : s.parameters) {
    if (p.is_grid())
      s.grid_points = checked_mul(s.grid_points, p.values.size());
    else
      s.has_distributions = true;
  }

  if (spec.contains("samples")) {
    s.samples = read_count(spec["samples"], "samples", 1, 1000000000);
    if (!s.has_distributions && s.samples > 1)
      fail("samples", "= " + std::to_string(s.samples) +
                          " without a distribution parameter repeats identical runs; valid: 1");
  } else if (s.has_distributions) {
    fail("samples",
         "is missing; a spec with a distribution needs the number of draws per grid point");
  }
  if (spec.contains("seed")) {
    const Json& v = spec["seed"];
    if (!v.is_number_unsigned())
      fail("seed", "= " + show(v) + " is not a whole number; valid: [0, 2^64 - 1]");
    s.seed = v.get<uint64_t>();
  } else if (s.has_distributions) {
    fail("seed", "is missing; a spec with a distribution must say its seed");
  }
  if (spec.contains("paired")) {
    if (!spec["paired"].is_boolean())
      fail("paired", "= " + show(spec["paired"]) + " is not a boolean");
    s.paired = spec["paired"].get<bool>();
  }

  s.runs = checked_mul(s.grid_points, s.samples);
  const uint64_t limit = force ? kMaxRunsWithForce : kMaxRunsWithoutForce;
  if (s.runs > limit) {
    std::string sizes;
    for (const auto& p : s.parameters)
      if (p.is_grid())
        sizes += (sizes.empty() ? "" : " x ") + p.name + " " + std::to_string(p.values.size());
    if (s.samples > 1)
      sizes += (sizes.empty() ? "" : " x ") + std::string("samples ") + std::to_string(s.samples);
    fail("parameters",
         "give " +
             (s.runs == std::numeric_limits<uint64_t>::max() ? std::string("over 2^64")
                                                             : std::to_string(s.runs)) +
             " runs (" + sizes + "); valid: at most " + std::to_string(limit) +
             (force ? "" : " without --force"));
  }

  // Metrics: checked against the documents a run of the base config produces.
  const Config base_cfg = io::config_from_json(base_doc);
  if (spec.contains("metrics")) {
    const Json& ms = spec["metrics"];
    if (!ms.is_array() || ms.empty())
      fail("metrics", "= " + show(ms) + " is not a non-empty list of metric names");
    for (size_t i = 0; i < ms.size(); ++i) {
      const std::string field = join_index("metrics", i);
      if (!ms[i].is_string()) fail(field, "= " + show(ms[i]) + " is not a metric name");
      const std::string m = ms[i].get<std::string>();
      if (const std::string why = check_metric_name(m, base_cfg); !why.empty())
        fail(field, "= " + show(ms[i]) + " " + why);
      if (std::find(s.metrics.begin(), s.metrics.end(), m) != s.metrics.end())
        fail(field, "= " + show(ms[i]) + " is listed twice");
      s.metrics.push_back(m);
    }
  } else {
    s.metrics = default_metrics();
  }
  if (spec.contains("rank_by")) {
    const Json& r = spec["rank_by"];
    if (r.is_array()) {
      if (r.empty()) fail("rank_by", "= [] is empty");
      for (size_t i = 0; i < r.size(); ++i)
        s.rank_by.push_back(read_rank_key(r[i], join_index("rank_by", i), s.metrics));
    } else {
      s.rank_by.push_back(read_rank_key(r, "rank_by", s.metrics));
    }
  } else if (spec.contains("metrics")) {
    s.rank_by.push_back({s.metrics.front(), false});
  } else {
    s.rank_by = {{"steps.settled_2pct", true}, {"steps.settling_2pct_s.max", false}};
  }
  if (spec.contains("top")) s.top = static_cast<int>(read_count(spec["top"], "top", 1, 1000));
  if (spec.contains("timeseries")) {
    const Json& t = spec["timeseries"];
    if (t.is_boolean()) {
      s.timeseries_every = t.get<bool>() ? 1 : 0;
    } else {
      check_keys(t, "timeseries", {"every"});
      s.timeseries_every =
          t.contains("every")
              ? static_cast<long>(read_count(t["every"], "timeseries.every", 1, 1000000))
              : 1;
    }
  }
  if (spec.contains("mcap")) {
    const Json& m = spec["mcap"];
    if (m.is_boolean()) {
      s.mcap_every = m.get<bool>() ? 1 : 0;
    } else if (m.is_object()) {
      check_keys(m, "mcap", {"every", "compression"});
      s.mcap_every = m.contains("every")
                         ? static_cast<long>(read_count(m["every"], "mcap.every", 1, 1000000))
                         : 1;
      if (m.contains("compression")) {
        const Json& c = m["compression"];
        if (c != "zstd" && c != "none")
          fail("mcap.compression", "= " + show(c) + " is not known; valid: zstd, none");
        s.mcap_zstd = c == "zstd";
      }
    } else {
      fail("mcap", "= " + show(m) + " is not a recording; valid: true, false or "
                   "{\"every\": N, \"compression\": \"zstd\"|\"none\"}");
    }
  }
  return s;
}

uint64_t run_seed(const SweepSpec& spec, uint64_t index) {
  return splitmix64_at(spec.seed, spec.paired ? index % spec.samples : index);
}

RunPoint expand(const SweepSpec& spec, uint64_t index) {
  if (index >= spec.runs)
    throw std::out_of_range("run " + std::to_string(index) + " is not in the sweep (" +
                            std::to_string(spec.runs) + " runs)");
  RunPoint r;
  r.index = index;
  r.seed = run_seed(spec, index);
  r.grid_index = index / spec.samples;
  r.sample = index % spec.samples;
  // Mixed radix, the last grid parameter fastest (nested loops in spec order).
  std::vector<size_t> coord(spec.parameters.size(), 0);
  uint64_t rest = r.grid_index;
  for (size_t i = spec.parameters.size(); i-- > 0;) {
    const Parameter& p = spec.parameters[i];
    if (!p.is_grid()) continue;
    coord[i] = rest % p.values.size();
    rest /= p.values.size();
  }
  r.parameters = Json::object();
  r.doc = spec.base_doc;
  for (size_t i = 0; i < spec.parameters.size(); ++i) {
    const Parameter& p = spec.parameters[i];
    Json value;
    if (p.is_grid()) {
      value = p.values[coord[i]];
    } else {
      SplitMix64 rng(splitmix64_at(r.seed, i));
      if (p.width == 0) {
        value = draw_one(*p.distribution, rng);
      } else {
        value = Json::array();
        for (size_t k = 0; k < p.width; ++k) value.push_back(draw_one(*p.distribution, rng));
      }
    }
    apply_parameter(r.doc, p, value);
    r.parameters[p.name] = std::move(value);
  }
  return r;
}

}  // namespace auvtune::studies::sweep
