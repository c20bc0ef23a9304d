#include "plot/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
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
  return plot_attitude_marked(runs, st, {});
}

Figure plot_attitude_marked(const std::vector<RunTrace>& runs, const PlotStyle& st,
                            const std::vector<TimeSpan>& marks) {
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
  spec.spans = marks;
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

namespace {

// Thrusters' colours: Okabe-Ito without the vermilion and black that the torque panels use,
// then three more; a layout of more than eight repeats them.
constexpr Rgba kThrusterColours[] = {{0, 114, 178},   {0, 158, 115},  {204, 121, 167},
                                     {230, 159, 0},   {86, 180, 233}, {140, 86, 75},
                                     {148, 103, 189}, {23, 190, 207}};
constexpr Rgba kDemandedColour{213, 94, 0};
constexpr Rgba kAchievedColour{20, 20, 20};

std::string signed_value(double v, const char* unit) {
  std::string s = v > 0 ? "+" : "";
  s += format_value(v);
  s += unit;
  return s;
}

}  // namespace

Figure plot_thrust(const PlantTrace& run, const PlotStyle& st, const std::vector<TimeSpan>& marks) {
  if (!run.thrusters())
    throw std::invalid_argument("plot_thrust: PlantTrace \"" + run.label + "\" has no thrusters");
  validate_plant_trace(run);
  FigureSpec spec;
  spec.title = st.title.empty() ? "Thrust and torque, " + run.label : st.title;
  spec.x_label = kTimeLabel;
  spec.hline_style = {st.limit_colour, 0.8 * st.line_width_px, 14.0, 6.0};
  spec.spans = marks;
  const std::size_t n = run.thrust_N.size();
  const std::size_t palette = std::size(kThrusterColours);
  PanelSpec thrust;
  thrust.y_label = "thrust F (N)";
  thrust.min_span = 1.0;
  // Thruster 1 drawn last, on top, as the first run is in the paper figures.
  for (std::size_t i = n; i-- > 0;)
    thrust.curves.push_back(
        {&run.t_s, run.thrust_N[i], {kThrusterColours[i % palette], 0.75 * st.line_width_px}});
  std::vector<double> limits;
  for (std::size_t i = 0; i < n; ++i)
    for (double l : {run.thrust_max_N[i], run.thrust_min_N[i]})
      if (std::find(limits.begin(), limits.end(), l) == limits.end()) limits.push_back(l);
  for (double l : limits) thrust.hlines.push_back({l, signed_value(l, " N")});
  spec.panels.push_back(std::move(thrust));
  const std::array<std::string, 3> labels = {"τ_x (N m)", "τ_y (N m)", "τ_z (N m)"};
  const LineStyle achieved{kAchievedColour, st.line_width_px};
  const LineStyle demanded{kDemandedColour, 0.9 * st.line_width_px, 9.0, 6.0};
  for (int a = 0; a < 3; ++a) {
    PanelSpec p;
    p.y_label = labels[a];
    p.min_span = 1.0;
    p.curves.push_back({&run.t_s, component(run.tau_achieved_B_Nm, a, 1.0), achieved});
    p.curves.push_back({&run.t_s, component(run.tau_demanded_B_Nm, a, 1.0), demanded});
    spec.panels.push_back(std::move(p));
  }
  // The legend names each thruster by its colour while the palette lasts; the limits are
  // labelled by their lines.
  // A thruster whose thrust is another's (a symmetric layout's pairs) is hidden under it: the
  // legend says so.
  const auto same_as = [&](std::size_t i) -> std::optional<std::size_t> {
    const auto& a = run.thrust_N[i];
    for (std::size_t j = 0; j < i; ++j) {
      const auto& b = run.thrust_N[j];
      bool same = true;
      for (std::size_t k = 0; k < a.size() && same; ++k)
        same = a[k] == b[k] || std::abs(a[k] - b[k]) <= 1e-9 * std::max(1.0, std::abs(a[k]));
      if (same) return j;
    }
    return std::nullopt;
  };
  if (n <= palette)
    for (std::size_t i = 0; i < n; ++i) {
      std::string name = "f";
      name += std::to_string(i + 1);
      if (const auto j = same_as(i)) name += " = f" + std::to_string(*j + 1);
      spec.legend.push_back({name, {kThrusterColours[i % palette], st.line_width_px}});
    }
  else
    spec.legend.push_back(
        {"f1 to f" + std::to_string(n) + " (colours repeat after f" + std::to_string(palette) + ")",
         {kThrusterColours[0], st.line_width_px}});
  spec.legend.push_back({"τ demanded", demanded});
  spec.legend.push_back({"τ achieved", achieved});
  return render_figure(spec, st);
}

Figure plot_measured(const std::vector<PlantTrace>& runs, const PlotStyle& st,
                     const std::vector<TimeSpan>& marks) {
  // Each run keeps its colour of the other figures: run i in run_colours[i].
  std::vector<std::size_t> with;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i].sensors()) with.push_back(i);
  if (with.empty()) throw std::invalid_argument("plot_measured: no run has sensors");
  for (std::size_t i : with) validate_plant_trace(runs[i]);
  FigureSpec spec;
  spec.title = st.title.empty() ? "Measured minus true attitude" : st.title;
  spec.x_label = kTimeLabel;
  spec.spans = marks;
  const std::array<std::string, 3> labels = {"φ_m − φ (deg)", "θ_m − θ (deg)", "ψ_m − ψ (deg)"};
  for (int a = 0; a < 3; ++a) {
    PanelSpec p;
    p.y_label = labels[a];
    p.min_span = 0.1;
    for (std::size_t j = with.size(); j-- > 0;) {
      const PlantTrace& r = runs[with[j]];
      p.curves.push_back({&r.t_s,
                          component(r.euler_error_measured_rad, a, kDegPerRad),
                          {run_line(st, with[j]).colour, 0.6 * st.line_width_px}});
    }
    spec.panels.push_back(std::move(p));
  }
  for (std::size_t i : with) spec.legend.push_back({runs[i].label, run_line(st, i)});
  return render_figure(spec, st);
}

}  // namespace auvtune::render
