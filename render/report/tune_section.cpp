#include "tune_section.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "config.hpp"
#include "io/json_text.hpp"
#include "studies/line_log.hpp"
#include "studies/tune/tuner.hpp"

namespace auvtune::render {
namespace fs = std::filesystem;
namespace tune = auvtune::studies::tune;
using io::Json;

namespace {

constexpr Rgba kFeasibleColour{0, 114, 178};
constexpr Rgba kInfeasibleColour{213, 94, 0};
constexpr Rgba kDominatedColour{120, 120, 120};

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
std::string num(const Json& v) { return v.is_number() ? num(v.get<double>()) : "none"; }
std::string num(const std::optional<double>& v) { return v ? num(*v) : "none"; }

std::optional<double> opt_number(const Json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return std::nullopt;
  return j[key].get<double>();
}

// A metric label as an axis label: the font's markup takes '_' for a subscript, so the unit
// suffix of the sweep names (settling_2pct_s, control_energy_N2m2s) becomes "(unit)" and the other
// underscores spaces. The tables keep the exact labels.
std::string axis_label(const std::string& label) {
  static const std::vector<std::pair<std::string, std::string>> kUnits = {
      {"_N2m2s", "N\u00b2 m\u00b2 s"},
      {"_Nm", "N m"},
      {"_deg_s", "deg s"},
      {"_deg", "deg"},
      {"_pct", "%"},
      {"_s", "s"}};
  std::string s = label, unit;
  const bool wrapped = !s.empty() && s.back() == ')';
  std::string body = wrapped ? s.substr(0, s.size() - 1) : s;
  for (const auto& [suffix, u] : kUnits)
    if (body.size() > suffix.size() &&
        body.compare(body.size() - suffix.size(), suffix.size(), suffix) == 0) {
      body.erase(body.size() - suffix.size());
      unit = u;
      break;
    }
  s = body + (wrapped ? ")" : "");
  for (size_t at; (at = s.find("pct")) != std::string::npos;) s.replace(at, 3, " %");
  std::replace(s.begin(), s.end(), '_', ' ');
  return unit.empty() ? s : s + " (" + unit + ")";
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::optional<double> csv_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

// pareto.csv (tuner.cpp's pareto_csv): point, task, epsilon, the minimised term, the limited
// term, objective, non_dominated, then the parameters.
void read_pareto(const fs::path& file, const std::string& field, TuneFolder& t) {
  std::ifstream in(file);
  const auto bad = [&](const std::string& why) {
    throw engine::ConfigError(field, field + " " + file.parent_path().string() + ": " +
                                         tune::kParetoFile + " " + why +
                                         "; valid: the file auvtune tune wrote");
  };
  std::string line;
  if (!std::getline(in, line)) bad("is empty");
  const auto head = split_csv_line(line);
  if (head.size() < 7 || head[0] != "point" || head[2] != "epsilon" || head[6] != "non_dominated")
    bad("has another header");
  t.minimised_label = head[3];
  t.limited_label = head[4];
  size_t row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    const auto c = split_csv_line(line);
    const auto a = c.size() >= 7 ? csv_number(c[3]) : std::nullopt;
    const auto b = c.size() >= 7 ? csv_number(c[4]) : std::nullopt;
    const auto p = c.size() >= 7 ? csv_number(c[0]) : std::nullopt;
    const auto k = c.size() >= 7 ? csv_number(c[1]) : std::nullopt;
    if (!a || !b || !p || !k || (c[6] != "0" && c[6] != "1"))
      bad("line " + std::to_string(row) + " does not read");
    t.pareto.push_back({static_cast<uint64_t>(*p), static_cast<uint64_t>(*k), csv_number(c[2]), *a,
                        *b, csv_number(c[5]), c[6] == "1"});
  }
}

ChartSeries marks(std::string label, Rgba colour, Marker m, double radius_px) {
  ChartSeries s;
  s.label = std::move(label);
  s.colour = colour;
  s.marker = m;
  s.marker_px = radius_px;
  return s;
}

}  // namespace

TuneFolder read_tune_folder(const fs::path& dir, const std::string& field) {
  const std::string valid = std::string("; valid: a folder written by auvtune tune (") +
                            tune::kPlanFile + " with format " + tune::kPlanFormat + ")";
  if (!fs::is_directory(dir))
    throw engine::ConfigError(field, field + " " + dir.string() + " is not a folder" + valid);
  std::optional<Json> plan;
  try {
    plan = io::parse_json_file(dir / tune::kPlanFile);
  } catch (const std::exception& e) {
    throw engine::ConfigError(field, field + " " + dir.string() + ": " + tune::kPlanFile +
                                         " is not JSON (" + e.what() + ")" + valid);
  }
  if (!plan)
    throw engine::ConfigError(field,
                              field + " " + dir.string() + " has no " + tune::kPlanFile + valid);
  if (!plan->is_object() || plan->value("format", "") != tune::kPlanFormat)
    throw engine::ConfigError(field, field + " " + dir.string() + ": " + tune::kPlanFile +
                                         " is not a tune's plan" + valid);
  TuneFolder t;
  t.name =
      (*plan)["name"].is_string() ? (*plan)["name"].get<std::string>() : dir.filename().string();

  // Every evaluation, in the tuner's order; a line the tuner would drop is left out here too.
  std::map<std::pair<uint64_t, uint64_t>, TuneEvaluation> by_order;
  const studies::LinesRead lines = studies::read_lines(dir / tune::kEvaluationsFile);
  t.unreadable_lines = lines.torn ? 1 : 0;
  for (const auto& line : lines.lines) {
    try {
      const Json j = io::parse_json(line);
      TuneEvaluation e{j.at("task").get<uint64_t>(), j.at("eval").get<uint64_t>(),
                       opt_number(j, "objective"), j.at("feasible").get<bool>()};
      if (!by_order.emplace(std::make_pair(e.eval, e.task), e).second) ++t.unreadable_lines;
    } catch (const std::exception&) {
      ++t.unreadable_lines;
    }
  }
  for (auto& [key, e] : by_order) t.evaluations.push_back(e);

  const fs::path best = dir / tune::kBestFile;
  if (fs::exists(best)) {
    std::optional<Json> b;
    try {
      b = io::parse_json_file(best);
    } catch (const std::exception& e) {
      throw engine::ConfigError(field, field + " " + dir.string() + ": " + tune::kBestFile +
                                           " is not JSON (" + e.what() + ")" + valid);
    }
    if (!b || !b->is_object())
      throw engine::ConfigError(
          field, field + " " + dir.string() + ": " + tune::kBestFile + " does not read" + valid);
    t.best = *b;
    t.finished = true;
  }
  if (fs::exists(dir / tune::kParetoFile)) read_pareto(dir / tune::kParetoFile, field, t);
  return t;
}

Chart plot_tune_convergence(const TuneFolder& t, const PlotStyle& style) {
  ChartSeries feasible = marks("feasible", kFeasibleColour, Marker::kDisc, 3.5);
  ChartSeries infeasible =
      marks("infeasible (a limit not met)", kInfeasibleColour, Marker::kRing, 4.0);
  ChartSeries none =
      marks("no objective (a run diverged), at the top", kInfeasibleColour, Marker::kCross, 5.0);
  ChartSeries best;
  best.label = "best so far";
  best.colour = kBestSoFarColour;
  best.line = best.steps = true;
  best.line_width_px = 3.0;
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& e : t.evaluations)
    if (e.objective) lo = std::min(lo, *e.objective), hi = std::max(hi, *e.objective);
  std::optional<double> so_far;
  for (size_t i = 0; i < t.evaluations.size(); ++i) {
    const TuneEvaluation& e = t.evaluations[i];
    const double n = static_cast<double>(i + 1);
    if (!e.objective) {
      none.x.push_back(n);
      none.y.push_back(hi >= lo ? hi : 1.0);
    } else {
      ChartSeries& s = e.feasible ? feasible : infeasible;
      s.x.push_back(n);
      s.y.push_back(*e.objective);
    }
    if (e.feasible && e.objective && (!so_far || *e.objective < *so_far)) {
      so_far = e.objective;
      best.x.push_back(n);
      best.y.push_back(*so_far);
    }
  }
  // Held to the last evaluation: the line shows how long the best stood.
  if (so_far && best.x.back() < static_cast<double>(t.evaluations.size())) {
    best.x.push_back(static_cast<double>(t.evaluations.size()));
    best.y.push_back(*so_far);
  }
  ChartSpec spec;
  spec.title = "Convergence of " + t.name + (t.finished ? "" : " (unfinished)");
  spec.x_label = "evaluation";
  spec.y_label = "objective";
  // A penalty for an unsettled step (5 s) beside a tuned 0.1 s: a linear axis would flatten
  // everything that matters into the bottom pixels.
  spec.log_y = lo > 0.0 && hi / lo >= 10.0;
  for (ChartSeries* s : {&feasible, &infeasible, &none})
    if (!s->x.empty()) spec.series.push_back(std::move(*s));
  spec.series.push_back(std::move(best));
  return plot_chart(spec, style);
}

Chart plot_tune_pareto(const TuneFolder& t, const PlotStyle& style) {
  if (t.pareto.empty()) throw std::invalid_argument("the tune " + t.name + " has no Pareto front");
  ChartSeries front = marks("non-dominated", kFrontColour, Marker::kDisc, 6.0);
  front.line = true;
  ChartSeries dominated = marks("dominated", kDominatedColour, Marker::kRing, 6.0);
  std::vector<const TuneParetoRow*> rows;
  for (const auto& r : t.pareto) rows.push_back(&r);
  std::sort(rows.begin(), rows.end(),
            [](const TuneParetoRow* a, const TuneParetoRow* b) { return a->limited < b->limited; });
  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
  for (const TuneParetoRow* r : rows) {
    ChartSeries& s = r->non_dominated ? front : dominated;
    s.x.push_back(r->limited);
    s.y.push_back(r->minimised);
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "P" + a temporary string.
    std::string label = "P";
    label += std::to_string(r->point);
    s.point_labels.push_back(std::move(label));
    xlo = std::min(xlo, r->limited), xhi = std::max(xhi, r->limited);
    ylo = std::min(ylo, r->minimised), yhi = std::max(yhi, r->minimised);
  }
  ChartSpec spec;
  spec.title = "Pareto front of " + t.name;
  spec.x_label = axis_label(t.limited_label) + ", bounded";
  spec.y_label = axis_label(t.minimised_label) + ", minimised";
  spec.log_x = xlo > 0.0 && xhi / xlo >= 10.0;
  spec.log_y = ylo > 0.0 && yhi / ylo >= 10.0;
  if (!front.x.empty()) spec.series.push_back(std::move(front));
  if (!dominated.x.empty()) spec.series.push_back(std::move(dominated));
  return plot_chart(spec, style);
}

namespace {

// "| label | start | best |" rows from two objects of best.json ({label: number or null}).
void object_rows(std::ostringstream& md, const Json& start, const Json& best, const char* key,
                 const std::string& prefix) {
  const Json& b = best.contains(key) && best[key].is_object() ? best[key] : Json::object();
  const Json empty = Json::object();
  const Json& s =
      start.is_object() && start.contains(key) && start[key].is_object() ? start[key] : empty;
  for (auto it = b.begin(); it != b.end(); ++it) {
    const Json sv = s.contains(it.key()) ? s[it.key()] : Json(nullptr);
    if (it.value().is_array()) {
      for (size_t k = 0; k < it.value().size(); ++k)
        md << "| " << prefix << it.key() << "[" << k << "] | "
           << (sv.is_array() && k < sv.size() ? num(sv[k]) : "none") << " | " << num(it.value()[k])
           << " |\n";
    } else {
      md << "| " << prefix << it.key() << " | " << num(sv) << " | " << num(it.value()) << " |\n";
    }
  }
}

std::string gains_md(const TuneFolder& t) {
  std::ostringstream md;
  const Json& b = *t.best;
  const Json start = b.contains("start") ? b["start"] : Json(nullptr);
  const size_t n = t.evaluations.size();
  size_t feasible = 0;
  for (const auto& e : t.evaluations) feasible += e.feasible;
  md << n << " evaluations (" << feasible << " feasible) of the "
     << b.value("controller", std::string("?")) << " controller's gains.";
  if (!b.value("feasible", false) || !b["objective"].is_number()) {
    md << " No candidate was feasible: there are no best gains.\n";
    return md.str();
  }
  md << " Best objective " << num(b["objective"]) << " at evaluation " << b.value("position", 0)
     << ", from " << num(start.is_object() ? start["objective"] : Json(nullptr))
     << " at the start.\n\n";
  md << "| quantity | start | best |\n|---|---|---|\n";
  md << "| objective | " << num(start.is_object() ? start["objective"] : Json(nullptr)) << " | "
     << num(b["objective"]) << " |\n";
  object_rows(md, start, b, "terms", "term ");
  object_rows(md, start, b, "constraints", "constraint ");
  object_rows(md, start, b, "parameters", "");
  if (b.contains("scenarios") && b["scenarios"].is_array())
    for (size_t s = 0; s < b["scenarios"].size(); ++s) {
      const Json& sb = b["scenarios"][s];
      const Json sv =
          start.is_object() && start.contains("scenarios") && s < start["scenarios"].size()
              ? start["scenarios"][s]["cost"]
              : Json(nullptr);
      md << "| cost on " << sb.value("name", std::string("?")) << " (weight " << num(sb["weight"])
         << ") | " << num(sv) << " | " << num(sb["cost"]) << " |\n";
    }
  if (b.contains("set") && b["set"].is_array() && !b["set"].empty()) {
    md << "\nTo run the best gains: auvtune run";
    for (const auto& s : b["set"])
      if (s.is_string()) md << " --set '" << s.get<std::string>() << "'";
    md << "\n";
  }
  return md.str();
}

std::string pareto_md(const TuneFolder& t) {
  std::ostringstream md;
  md << "Pareto front by the \u03b5-constraint method: each point minimises " << t.minimised_label
     << " with " << t.limited_label << " at most its limit \u03b5 (none for the two anchors, which "
     << "minimise one term each). The gains of each point are in " << tune::kParetoFile << ".\n\n";
  md << "| point | task | limit \u03b5 | " << t.minimised_label << " | " << t.limited_label
     << " | objective | non-dominated |\n|---|---|---|---|---|---|---|\n";
  for (const auto& r : t.pareto)
    md << "| P" << r.point << " | " << r.task << " | " << (r.epsilon ? num(*r.epsilon) : "none")
       << " | " << num(r.minimised) << " | " << num(r.limited) << " | " << num(r.objective) << " | "
       << (r.non_dominated ? "yes" : "no") << " |\n";
  return md.str();
}

}  // namespace

FigureSection build_tune_section(const TuneFolder& t, const TuneSectionOptions& o) {
  FigureSection sec;
  sec.title = "Tuning: " + t.name;
  PlotStyle style;
  style.width_px = o.figure_width_px;
  style.height_px = o.figure_height_px;
  style.font_path = o.font_path;
  std::ostringstream md;
  if (!t.finished)
    md << "The tune is unfinished (no " << tune::kBestFile << "): the convergence of the "
       << t.evaluations.size() << " evaluations so far. Rerun auvtune tune with the same spec "
       << "and --out to finish it.\n\n";
  if (t.unreadable_lines > 0)
    md << t.unreadable_lines << " line(s) of " << tune::kEvaluationsFile
       << " did not read (torn by a kill, or duplicated) and are left out.\n\n";
  if (t.best) md << gains_md(t) << "\n";
  if (!t.pareto.empty()) md << pareto_md(t);
  sec.md = md.str();

  const Chart conv = plot_tune_convergence(t, style);
  sec.figures.push_back({"tune-convergence.png",
                         "Convergence of " + t.name +
                             ": the objective of each evaluation (in the tuner's order: " +
                             "the tasks in lockstep) and the best feasible objective so far" +
                             (conv.log_y ? "; log scale" : ""),
                         encode_png(conv.figure.image, o.png_level)});
  if (!t.pareto.empty()) {
    const Chart front = plot_tune_pareto(t, style);
    sec.figures.push_back({"tune-pareto.png",
                           "Pareto front of " + t.name + ": " + t.minimised_label + " against " +
                               t.limited_label + "; non-dominated points joined, P0 to P" +
                               std::to_string(t.pareto.size() - 1) + " as in the table",
                           encode_png(front.figure.image, o.png_level)});
  }
  return sec;
}

FigureSection build_tune_section(const fs::path& dir, const TuneSectionOptions& o,
                               const std::string& field) {
  return build_tune_section(read_tune_folder(dir, field), o);
}

}  // namespace auvtune::render
