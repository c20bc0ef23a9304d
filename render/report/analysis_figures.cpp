#include "analysis_figures.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "image.hpp"
#include <cmath>
#include <numbers>

namespace auvtune::render {
namespace {

using studies::analysis::AnalysisResult;
using studies::analysis::Pole;

constexpr double kPi = std::numbers::pi;
const Rgba kGuide{170, 170, 170};
const Rgba kPoleColour{200, 0, 0};

ChartSeries series(std::string label, std::vector<double> x, std::vector<double> y, Rgba colour,
                   std::optional<Marker> marker = std::nullopt) {
  ChartSeries s;
  s.label = std::move(label);
  s.x = std::move(x);
  s.y = std::move(y);
  s.colour = colour;
  s.marker = marker;
  return s;
}

// Rays of constant damping and half circles of constant natural frequency up to `radius`.
void add_guides(ChartSpec& spec, double radius) {
  for (double zeta : {0.2, 0.4, 0.6, 0.8}) {
    const double a = std::acos(zeta);
    ChartSeries ray = series("", {0.0, -radius * zeta}, {0.0, radius * std::sin(a)}, kGuide);
    ray.line = true;
    ray.line_width_px = 1.0;
    ray.point_labels = {"", "zeta " + std::to_string(zeta).substr(0, 3)};
    spec.series.push_back(ray);
    ChartSeries low = ray;
    low.y = {0.0, -radius * std::sin(a)};
    low.point_labels.clear();
    spec.series.push_back(low);
  }
  for (double f : {0.25, 0.5, 0.75, 1.0}) {
    ChartSeries arc = series("", {}, {}, kGuide);
    arc.line = true;
    arc.line_width_px = 1.0;
    for (int k = 0; k <= 60; ++k) {
      const double t = kPi / 2.0 + kPi * k / 60.0;
      arc.x.push_back(f * radius * std::cos(t));
      arc.y.push_back(f * radius * std::sin(t));
    }
    arc.point_labels.assign(arc.x.size(), "");
    char b[32];
    std::snprintf(b, sizeof b, "%.3g rad/s", f * radius);
    arc.point_labels[45] = b;
    spec.series.push_back(arc);
  }
}

Chart pole_map(const AnalysisResult& r, double max_wn, const std::string& title, const PlotStyle& style) {
  ChartSpec spec;
  spec.title = title;
  spec.x_label = "Re s (1/s)";
  spec.y_label = "Im s (rad/s)";
  double radius = 0.0;
  ChartSeries poles = series("closed-loop poles", {}, {}, kPoleColour, Marker::kCross);
  poles.marker_px = 7.0;
  for (const Pole& p : r.poles) {
    if (!p.s || p.wn_radps > max_wn) continue;
    radius = std::max(radius, p.wn_radps);
    poles.x.push_back(p.s->real());
    poles.y.push_back(p.s->imag());
    if (p.pair) {
      poles.x.push_back(p.s->real());
      poles.y.push_back(-p.s->imag());
    }
  }
  add_guides(spec, radius > 0.0 ? 1.1 * radius : 1.0);
  spec.series.push_back(poles);
  return plot_chart(spec, style);
}

}  // namespace

std::vector<AnalysisFigure> analysis_figures(const AnalysisResult& r, const PlotStyle& style) {
  std::vector<AnalysisFigure> out;
  const std::string who = r.controller + ", " + r.op.kind + (r.op.kind == "run" ? " at " + std::to_string(r.op.t_s).substr(0, 5) + " s" : "");
  const std::string all_title = "Closed-loop poles (" + who + ")";
  out.push_back({"poles", all_title, pole_map(r, std::numeric_limits<double>::infinity(), all_title, style)});
  // The slow poles close up: the slowest third of the finite ones' |s|, at least 2 rad/s.
  std::vector<double> wn;
  for (const Pole& p : r.poles)
    if (p.s) wn.push_back(p.wn_radps);
  if (!wn.empty()) {
    std::sort(wn.begin(), wn.end());
    const double cut = std::max(2.0, 1.2 * wn[wn.size() / 3]);
    const std::string slow_title =
        "Slow closed-loop poles, |s| <= " + std::to_string(cut).substr(0, 5) + " rad/s (" + who + ")";
    out.push_back({"poles_slow", slow_title, pole_map(r, cut, slow_title, style)});
  }

  ChartSpec mag, phase;
  mag.title = "Loop transfer at the actuators, magnitude (" + who + ")";
  phase.title = "Loop transfer at the actuators, phase (" + who + ")";
  mag.x_label = phase.x_label = "ω (rad/s)";
  mag.y_label = "|L| (dB)";
  phase.y_label = "∠L (deg)";
  mag.log_x = phase.log_x = true;
  // The references the margins are measured from: 0 dB and -180 deg.
  if (!r.axes.empty() && !r.axes[0].w_radps.empty()) {
    const std::vector<double> ends = {r.axes[0].w_radps.front(), r.axes[0].w_radps.back()};
    ChartSeries zero = series("", ends, {0.0, 0.0}, kGuide);
    zero.line = true;
    zero.line_width_px = 1.0;
    ChartSeries minus180 = series("", ends, {-180.0, -180.0}, kGuide);
    minus180.line = true;
    minus180.line_width_px = 1.0;
    mag.series.push_back(zero);
    phase.series.push_back(minus180);
  }
  for (size_t i = 0; i < r.axes.size(); ++i) {
    const auto& a = r.axes[i];
    const Rgba c = kAxisColours[i % kAxisColours.size()];
    // The margins go in the legend: labels at the crossovers of three similar loops overlap.
    const auto& mg = a.margins;
    char legend[160];
    if (a.open()) std::snprintf(legend, sizeof legend, "%s: no loop gain", a.axis.c_str());
    else std::snprintf(legend, sizeof legend, "%s: PM %s, GM %s", a.axis.c_str(),
                  mg.phase_margin_deg ? (std::to_string(std::lround(*mg.phase_margin_deg)) + "°").c_str() : "∞",
                  mg.gain_margin_db ? (std::to_string(std::lround(*mg.gain_margin_db)) + " dB").c_str() : "∞");
    ChartSeries m = series(legend, a.w_radps, a.magnitude_db, c);
    m.line = true;
    ChartSeries p = series(legend, a.w_radps, a.phase_deg, c);
    p.line = true;
    mag.series.push_back(m);
    phase.series.push_back(p);
    // The margins marked: the gain crossover on both, the phase crossover with the gain margin.
    if (mg.crossover_w_radps && mg.phase_margin_deg) {
      ChartSeries x = series("", {*mg.crossover_w_radps}, {0.0}, c, Marker::kDisc);
      x.marker_px = 6.0;
      mag.series.push_back(x);
      // The phase at the crossover on the unwrapped curve (-180 deg + PM, modulo 360).
      const auto it = std::lower_bound(a.w_radps.begin(), a.w_radps.end(), *mg.crossover_w_radps);
      const size_t k = std::min<size_t>(it - a.w_radps.begin(), a.phase_deg.size() - 1);
      ChartSeries y = series("", {*mg.crossover_w_radps}, {a.phase_deg[k]}, c, Marker::kDisc);
      y.marker_px = 6.0;
      phase.series.push_back(y);
    }
    if (mg.gain_margin_w_radps && mg.gain_margin_db) {
      ChartSeries g = series("", {*mg.gain_margin_w_radps}, {-*mg.gain_margin_db}, c, Marker::kDisc);
      g.marker_px = 6.0;
      mag.series.push_back(g);
    }
    // The engine's measured points, rings on top.
    ChartSeries sm = series("", {}, {}, c, Marker::kRing), sp = sm;
    for (const auto& s : r.simulated) {
      if (s.axis != a.axis) continue;
      const double w = 2.0 * kPi * s.frequency_hz;
      sm.x.push_back(w);
      sm.y.push_back(s.magnitude_db);
      sp.x.push_back(w);
      sp.y.push_back(s.phase_deg);
    }
    if (!sm.x.empty()) {
      sm.label = sp.label = "engine";
      sm.marker_px = sp.marker_px = 7.0;
      mag.series.push_back(sm);
      phase.series.push_back(sp);
    }
  }
  out.push_back({"bode_magnitude", mag.title, plot_chart(mag, style)});
  out.push_back({"bode_phase", phase.title, plot_chart(phase, style)});
  return out;
}

}  // namespace auvtune::render

namespace auvtune::render {

studies::analysis::AnalysisResult report_analysis(const engine::Config& run_config) {
  studies::analysis::AnalysisSpec s;
  s.config = run_config;
  s.op.at_s = run_config.scenario.duration_s;
  s.op.estimates_live = false;
  s.simulate = false;
  return studies::analysis::analyze(s);
}

FigureSection build_analysis_section(const AnalysisResult& r, int png_level) {
  FigureSection sec;
  sec.title = "Linear analysis: " + r.controller;
  std::ostringstream md;
  char b[256];
  const auto& op = r.op;
  std::snprintf(b, sizeof b,
                "Linearised at t = %.3g s (attitude %.2f, %.2f, %.2f deg; surge setpoint %.2f m/s)%s, "
                "by central differences of the engine's step; %s.\n\n",
                op.t_s, op.attitude_deg.x(), op.attitude_deg.y(), op.attitude_deg.z(), op.speed_mps,
                r.controller == "adaptive" ? " with Theta-hat frozen there" : "",
                r.stable ? "the closed loop is stable" : "the closed loop is UNSTABLE");
  md << b;
  md << "| pole s (1/s) | ωn (rad/s) | ζ | τ (s) | dominant state |\n|---|---|---|---|---|\n";
  int shown = 0;
  for (const Pole& p : r.poles) {
    if (!p.s || shown++ >= 10) continue;
    std::snprintf(b, sizeof b, "| %.4f%s | %.4g | %.3f | %s | %s |\n", p.s->real(),
                  p.pair ? (" ± j" + std::to_string(p.s->imag()).substr(0, 7)).c_str() : "", p.wn_radps, p.zeta,
                  p.tau_s ? std::to_string(*p.tau_s).substr(0, 6).c_str() : "-", p.dominant.c_str());
    md << b;
  }
  md << "\n| axis | gain margin (dB) | phase margin (deg) | crossover (rad/s) | delay margin (ms) | disk α | "
        "disk gain margin (dB) | disk phase margin (deg) |\n|---|---|---|---|---|---|---|---|\n";
  const auto num = [](const std::optional<double>& v, double scale) {
    if (!v) return std::string("∞");
    char t[32];
    std::snprintf(t, sizeof t, "%.2f", *v * scale);
    return std::string(t);
  };
  for (const auto& a : r.axes) {
    const auto& m = a.margins;
    if (a.open()) {
      md << "| " << a.axis << " | " << (a.saturated ? "clipped at the operating point" : "no actuator authority")
         << ": no loop gain, no margins | | | | | | |\n";
      continue;
    }
    md << "| " << a.axis << " | " << num(m.gain_margin_db, 1) << " | " << num(m.phase_margin_deg, 1) << " | "
       << num(m.crossover_w_radps, 1) << " | " << num(m.delay_margin_s, 1e3) << " | " << num(m.disk_alpha, 1)
       << " | " << num(m.disk_gain_margin_db, 1) << " | " << num(m.disk_phase_margin_deg, 1) << " |\n";
  }
  for (const std::string& w : r.warnings) md << "\n- warning: " << w;
  if (!r.warnings.empty()) md << "\n";
  for (const auto& f : analysis_figures(r)) {
    if (f.name == "poles") continue;  // the slow poles say more at report size
    sec.figures.push_back({"analysis_" + r.controller + "_" + f.name + ".png", f.caption,
                           encode_png(f.chart.figure.image, png_level)});
  }
  sec.md = md.str();
  return sec;
}

}  // namespace auvtune::render
