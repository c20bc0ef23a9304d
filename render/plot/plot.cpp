#include "plot/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "plot/figure.hpp"

namespace auvtune::render {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr const char* kTimeLabel = "time t (s)";

void check_runs(const std::vector<RunTrace>& runs, const char* figure) {
  if (runs.empty())
    throw std::invalid_argument(std::string(figure) + ": runs is empty (nothing to plot)");
  for (const auto& r : runs) validate_trace(r);
}

std::vector<double> component(const std::vector<Eigen::Vector3d>& v, int axis, double scale) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i][axis] * scale;
  return out;
}

LineStyle run_line(const PlotStyle& st, std::size_t i) {
  return {st.run_colours[i % st.run_colours.size()], st.line_width_px};
}

// Shortest decimal form of a limit for its label: "50", "12.5".
std::string format_value(double v) {
  int d = 0;
  while (d < 3 && std::abs(v * std::pow(10.0, d) - std::round(v * std::pow(10.0, d))) > 1e-9) ++d;
  return format_tick(v, d);
}

// One panel per axis of `field`, every run solid in its colour.
FigureSpec per_axis_figure(const std::vector<RunTrace>& runs, const PlotStyle& st,
                           std::string title, const std::array<std::string, 3>& y_labels,
                           std::vector<Eigen::Vector3d> RunTrace::*field, double scale,
                           double min_span) {
  FigureSpec spec;
  spec.title = st.title.empty() ? std::move(title) : st.title;
  spec.x_label = kTimeLabel;
  for (int a = 0; a < 3; ++a) {
    PanelSpec p;
    p.y_label = y_labels[a];
    p.min_span = min_span;
    // The first run is drawn last, on top: the runs overlap wherever they agree, and the
    // caller's first trace (the legend's first entry) is the one that should stay visible.
    for (std::size_t i = runs.size(); i-- > 0;)
      p.curves.push_back({&runs[i].t_s, component(runs[i].*field, a, scale), run_line(st, i)});
    spec.panels.push_back(std::move(p));
  }
  for (std::size_t i = 0; i < runs.size(); ++i)
    spec.legend.push_back({runs[i].label, run_line(st, i)});
  return spec;
}

}  // namespace

Figure plot_attitude(const std::vector<RunTrace>& runs, const PlotStyle& st) {
  check_runs(runs, "plot_attitude");
  // Roll stays near zero in the paper's schedule: 2 deg of range at least keeps its panel from
  // magnifying hundredths of a degree into a full-height scribble.
  FigureSpec spec = per_axis_figure(runs, st, "Attitude: actual and desired",
                                    {"roll φ (deg)", "pitch θ (deg)", "yaw ψ (deg)"},
                                    &RunTrace::euler_rad, kDegPerRad, 2.0);
  // The setpoint drawn dashed over the runs, once per distinct schedule: runs of one scenario
  // share it, and drawing it twice would only hide the curves more.
  std::vector<const RunTrace*> drawn;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunTrace& r = runs[i];
    bool same = false;
    for (const RunTrace* d : drawn)
      same = same || (d->t_s == r.t_s && d->euler_d_rad == r.euler_d_rad);
    if (same) continue;
    LineStyle ls{st.setpoint_colour, 0.8 * st.line_width_px, 9.0, 6.0};
    std::string label = "desired";
    if (!drawn.empty()) {  // a second, different schedule: a darker shade of its run's colour
      const Rgba c = run_line(st, i).colour;
      ls.colour = {std::uint8_t(c.r * 0.6), std::uint8_t(c.g * 0.6), std::uint8_t(c.b * 0.6), 255};
      label = "desired (" + r.label + ")";
    }
    for (int a = 0; a < 3; ++a)
      spec.panels[a].curves.push_back({&r.t_s, component(r.euler_d_rad, a, kDegPerRad), ls});
    spec.legend.push_back({label, ls});
    drawn.push_back(&r);
  }
  return render_figure(spec, st);
}

Figure plot_rates(const std::vector<RunTrace>& runs, const PlotStyle& st) {
  check_runs(runs, "plot_rates");
  const bool deg = st.rates_deg_per_s;
  const std::string unit = deg ? " (deg/s)" : " (rad/s)";
  const FigureSpec spec =
      per_axis_figure(runs, st, "Body angular velocity",
                      {"roll rate p" + unit, "pitch rate q" + unit, "yaw rate r" + unit},
                      &RunTrace::w_B_radps, deg ? kDegPerRad : 1.0, deg ? 5.0 : 0.1);
  return render_figure(spec, st);
}

Figure plot_moments(const std::vector<RunTrace>& runs, const PlotStyle& st) {
  check_runs(runs, "plot_moments");
  FigureSpec spec =
      per_axis_figure(runs, st, "Control moments", {"τ_x (N m)", "τ_y (N m)", "τ_z (N m)"},
                      &RunTrace::tau_B_Nm, 1.0, 1.0);
  spec.hline_style = {st.limit_colour, 0.8 * st.line_width_px, 14.0, 6.0};
  std::vector<double> limits;
  for (const auto& r : runs)
    if (std::find(limits.begin(), limits.end(), r.torque_limit_Nm) == limits.end())
      limits.push_back(r.torque_limit_Nm);
  for (auto& p : spec.panels)
    for (double l : limits) {
      // Appended rather than prefixed: GCC 12 warns falsely (-Wrestrict) on "+" + string.
      std::string upper = "+";
      upper += format_value(l) + " N m";
      p.hlines.push_back({l, upper});
      p.hlines.push_back({-l, format_value(-l) + " N m"});
    }
  std::string lim = "±" + format_value(limits[0]);
  for (std::size_t i = 1; i < limits.size(); ++i) lim += ", ±" + format_value(limits[i]);
  spec.legend.push_back({"limit " + lim + " N m", spec.hline_style});
  return render_figure(spec, st);
}

}  // namespace auvtune::render
