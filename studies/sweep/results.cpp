#include "results.hpp"


#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/json_text.hpp"
#include "studies/line_log.hpp"

namespace auvtune::studies::sweep {
namespace fs = std::filesystem;
namespace {



std::string csv_cell(const Json& v) {
  if (v.is_null()) return "";
  std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string fmt_metric(const std::optional<double>& v) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", *v);
  return buf;
}

std::string fmt_value(const Json& v) {
  if (v.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v.get<double>());
    return buf;
  }
  if (v.is_array()) {
    std::string s = "[";
    for (size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + fmt_value(v[k]);
    return s + "]";
  }
  return v.is_string() ? v.get<std::string>() : v.dump();
}

// Ascending by each key in turn (descending for "max"); a missing value ranks after every number;
// the index breaks ties, so the order is total and the same everywhere.
bool better(const SweepSpec& spec, const std::vector<size_t>& key_pos, const RunRecord& a,
            const RunRecord& b) {
  for (size_t k = 0; k < spec.rank_by.size(); ++k) {
    const auto& va = a.metrics[key_pos[k]];
    const auto& vb = b.metrics[key_pos[k]];
    if (va.has_value() != vb.has_value()) return va.has_value();
    if (!va || *va == *vb) continue;
    return spec.rank_by[k].descending ? *va > *vb : *va < *vb;
  }
  return a.index < b.index;
}

std::string grid_label(const SweepSpec& spec, const RunRecord& r) {
  std::string s;
  for (const auto& p : spec.parameters) {
    if (!p.is_grid()) continue;
    s += (s.empty() ? "" : ", ") + p.name + " = " + fmt_value(r.parameters.value(p.name, Json()));
  }
  return s.empty() ? "all runs" : s;
}

void spread_table(std::ostringstream& out, const SweepSpec& spec, const SpreadGroup& g) {
  out << "\n### Spread: " << g.title << " (" << g.members.size() << " runs: " << g.counts.ok
      << " ok, " << g.counts.diverged << " diverged, " << g.counts.invalid << " invalid; ok runs only)\n\n"
      << "| metric | n | min | median | p95 | max |\n|---|---|---|---|---|---|\n";
  for (size_t m = 0; m < spec.metrics.size(); ++m) {
    const MetricSpread sp = metric_spread(g.members, m);
    out << "| " << spec.metrics[m] << " | " << sp.n;
    if (sp.n == 0) {
      out << " | - | - | - | - |\n";
      continue;
    }
    for (double x : {sp.min, sp.median, sp.p95, sp.max}) out << " | " << fmt_metric(x);
    out << " |\n";
  }
}

}  // namespace

// The spread of metric m over the ok runs of a group.
MetricSpread metric_spread(const std::vector<const RunRecord*>& group, size_t m) {
  std::vector<double> v;
  for (const auto* r : group)
    if (r->status == kStatusOk && r->metrics[m]) v.push_back(*r->metrics[m]);
  std::sort(v.begin(), v.end());
  MetricSpread sp;
  sp.n = v.size();
  if (!v.empty()) {
    sp.min = percentile(v, 0.0);
    sp.median = percentile(v, 0.5);
    sp.p95 = percentile(v, 0.95);
    sp.max = percentile(v, 1.0);
  }
  return sp;
}


double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::nan("");
  const double pos = p * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * frac;
}

ReadBack read_results(const fs::path& path, const SweepSpec& spec) {
  ReadBack back;
  const LinesRead text = read_lines(path);
  bool completion_last = false, completion_seen = false;
  for (const std::string& line : text.lines) {
    completion_last = false;
    if (auto rec = parse_record(spec, line)) {
      if (rec->finished() && !back.records.count(rec->index)) {
        back.records.emplace(rec->index, std::move(*rec));
        continue;
      }
    } else {
      try {
        const Json j = io::parse_json(line);
        if (j.is_object() && j.value("complete", false) &&
            j.value("runs", uint64_t{0}) == back.records.size()) {
          completion_last = completion_seen = true;
          continue;
        }
      } catch (const io::JsonTextError&) {
      }
    }
    ++back.dropped;
    back.needs_rewrite = true;
  }
  if (text.torn) ++back.dropped, back.needs_rewrite = true;
  back.completed = completion_last && !back.needs_rewrite;
  // A completion record that no longer ends the file would be buried by appends.
  if (completion_seen && !back.completed) back.needs_rewrite = true;
  return back;
}

ResultsFile::ResultsFile(fs::path path, const SweepSpec& spec)
    : path_(std::move(path)), spec_(spec), log_(path_) {
  ReadBack back = read_results(path_, spec_);
  records_ = std::move(back.records);
  dropped_ = back.dropped;
  completed_ = back.completed;
  if (back.needs_rewrite) {
    std::string text;
    for (const auto& [i, r] : records_) text += r.line + "\n";
    log_.rewrite(text);
  }
}

void ResultsFile::append(const RunRecord& rec) {
  log_.append(rec.line);
  std::lock_guard lk(mu_);
  if (rec.finished()) {
    records_.insert_or_assign(rec.index, rec);
  } else {
    if (failed_++ == 0) first_error_ = "run " + std::to_string(rec.index) + ": " + rec.line;
  }
}

Json completion_record(const std::map<uint64_t, RunRecord>& records, double wall_s) {
  size_t ok = 0, diverged = 0, invalid = 0;
  for (const auto& [i, r] : records) {
    ok += r.status == kStatusOk;
    diverged += r.status == kStatusDiverged;
    invalid += r.status == kStatusInvalid;
  }
  Json j;
  j["complete"] = true;
  j["runs"] = records.size();
  j["ok"] = ok;
  j["diverged"] = diverged;
  j["invalid"] = invalid;
  j["timing"] = {{"wall_s", wall_s}};
  return j;
}

std::string results_text(const std::map<uint64_t, RunRecord>& records, double wall_s) {
  std::string text;
  for (const auto& [i, r] : records) text += r.line + "\n";
  return text + completion_record(records, wall_s).dump() + "\n";
}

void ResultsFile::finalize(double wall_s) {
  std::lock_guard lk(mu_);
  log_.rewrite(results_text(records_, wall_s));
  completed_ = true;
}

std::string summary_csv(const SweepSpec& spec, const std::map<uint64_t, RunRecord>& records) {
  std::string out = "index,seed,status";
  for (const auto& p : spec.parameters)
    for (const auto& c : p.columns) out.append(",").append(csv_cell(c));
  for (const auto& m : spec.metrics) out.append(",").append(csv_cell(m));
  out += "\n";
  for (const auto& [i, r] : records) {
    out.append(std::to_string(i))
        .append(",")
        .append(std::to_string(run_seed(spec, i)))
        .append(",")
        .append(r.status);
    for (const auto& p : spec.parameters) {
      const Json v = r.parameters.value(p.name, Json());
      if (p.columns.size() == 1) {
        out.append(",").append(csv_cell(v));
      } else {
        for (size_t k = 0; k < p.columns.size(); ++k)
          out.append(",").append(csv_cell(v.is_array() && k < v.size() ? v[k] : Json()));
      }
    }
    for (const auto& m : r.metric_json) out.append(",").append(csv_cell(m));
    out += "\n";
  }
  return out;
}

StatusCounts count_status(const std::vector<const RunRecord*>& runs) {
  StatusCounts c;
  for (const auto* r : runs) {
    c.ok += r->status == kStatusOk;
    c.diverged += r->status == kStatusDiverged;
    c.invalid += r->status == kStatusInvalid;
  }
  return c;
}

std::vector<const RunRecord*> best_runs(const SweepSpec& spec,
                                        const std::map<uint64_t, RunRecord>& records) {
  std::vector<const RunRecord*> ok;
  for (const auto& [i, r] : records)
    if (r.status == kStatusOk) ok.push_back(&r);
  std::vector<size_t> key_pos;
  for (const auto& k : spec.rank_by)
    key_pos.push_back(std::find(spec.metrics.begin(), spec.metrics.end(), k.metric) -
                      spec.metrics.begin());
  std::sort(ok.begin(), ok.end(),
            [&](const RunRecord* a, const RunRecord* b) { return better(spec, key_pos, *a, *b); });
  ok.resize(std::min<size_t>(ok.size(), static_cast<size_t>(spec.top)));
  return ok;
}

std::vector<SpreadGroup> spread_groups(const SweepSpec& spec,
                                       const std::map<uint64_t, RunRecord>& records) {
  std::vector<SpreadGroup> out;
  if (!spec.has_distributions) return out;
  std::map<uint64_t, std::vector<const RunRecord*>> groups;
  std::vector<const RunRecord*> all;
  for (const auto& [i, r] : records) {
    groups[i / spec.samples].push_back(&r);
    all.push_back(&r);
  }
  if (groups.size() <= 12) {
    for (auto& [g, members] : groups)
      out.push_back({grid_label(spec, *members.front()), members, count_status(members)});
  } else {
    out.push_back({"all " + std::to_string(groups.size()) + " grid points together", all,
                   count_status(all)});
  }
  return out;
}

std::string summary_table(const SweepSpec& spec, const std::map<uint64_t, RunRecord>& records) {
  std::ostringstream out;
  std::vector<const RunRecord*> all;
  for (const auto& [i, r] : records) all.push_back(&r);
  const StatusCounts c = count_status(all);
  out << "# " << spec.name << ": " << records.size() << " runs (" << c.ok << " ok, " << c.diverged
      << " diverged, " << c.invalid << " invalid)\n";

  std::string keys;
  for (const auto& k : spec.rank_by)
    keys += (keys.empty() ? "" : ", then ") + k.metric + (k.descending ? " (max)" : " (min)");
  const auto best = best_runs(spec, records);
  out << "\n## Best " << best.size() << " by " << keys << "\n\n| rank | index |";
  for (const auto& p : spec.parameters) out << " " << p.name << " |";
  for (const auto& m : spec.metrics) out << " " << m << " |";
  out << "\n|---|---|";
  for (size_t col = 0; col < spec.parameters.size() + spec.metrics.size(); ++col) out << "---|";
  out << "\n";
  for (size_t k = 0; k < best.size(); ++k) {
    const RunRecord& r = *best[k];
    out << "| " << k + 1 << " | " << r.index << " |";
    for (const auto& p : spec.parameters)
      out << " " << fmt_value(r.parameters.value(p.name, Json())) << " |";
    for (const auto& m : r.metrics) out << " " << fmt_metric(m) << " |";
    out << "\n";
  }
  for (const auto& g : spread_groups(spec, records)) spread_table(out, spec, g);
  return out.str();
}

Json summary_json(const SweepSpec& spec, const std::map<uint64_t, RunRecord>& records) {
  std::vector<const RunRecord*> all;
  for (const auto& [i, r] : records) all.push_back(&r);
  const StatusCounts c = count_status(all);
  Json rank = Json::array();
  for (const auto& k : spec.rank_by)
    rank.push_back({{"metric", k.metric}, {"order", k.descending ? "max" : "min"}});
  Json best = Json::array();
  for (const auto* r : best_runs(spec, records))
    best.push_back(without_timing(io::parse_json(r->line)));
  Json spread = Json::array();
  for (const auto& g : spread_groups(spec, records)) {
    Json metrics = Json::object();
    for (size_t m = 0; m < spec.metrics.size(); ++m) {
      const MetricSpread sp = metric_spread(g.members, m);
      metrics[spec.metrics[m]] =
          sp.n == 0 ? Json{{"n", 0}}
                    : Json{{"n", sp.n}, {"min", sp.min}, {"median", sp.median}, {"p95", sp.p95},
                           {"max", sp.max}};
    }
    spread.push_back({{"group", g.title},
                      {"runs", g.members.size()},
                      {"ok", g.counts.ok},
                      {"diverged", g.counts.diverged},
                      {"invalid", g.counts.invalid},
                      {"metrics", metrics}});
  }
  return {{"runs", records.size()}, {"ok", c.ok},          {"diverged", c.diverged},
          {"invalid", c.invalid},   {"rank_by", rank},     {"best", best},
          {"spread", spread}};
}

}  // namespace auvtune::studies::sweep
