// The layout shared by the three paper figures: a title, a legend row, panels stacked on one
// time axis. plot.cpp says what goes in each panel; this draws it.
#pragma once

#include <string>
#include <vector>

#include "plot/plot.hpp"

namespace auvtune::render {

// How a curve is stroked; lengths in px at 1200 x 900, scaled with the figure.
struct LineStyle {
  Rgba colour;
  double width_px = 2.0;
  double dash_on_px = 0.0;  // 0: solid
  double dash_off_px = 0.0;
};

struct SeriesSpec {
  const std::vector<double>* t_s = nullptr;
  std::vector<double> v;  // display unit, same length as *t_s
  LineStyle line;
};

struct HLineSpec {
  double v = 0.0;
  std::string label;  // drawn in the right margin, level with the line
};

struct PanelSpec {
  std::string y_label;             // markup, with its unit
  double min_span = 0.0;           // smallest range shown, so flat data is not blown up to noise
  std::vector<SeriesSpec> curves;  // in drawing order: runs, then the setpoints on top
  std::vector<HLineSpec> hlines;   // drawn on top of the curves in FigureSpec::hline_style
};

struct LegendSpec {
  std::string label;
  LineStyle line;
};

struct FigureSpec {
  std::string title;
  std::string x_label;
  std::vector<PanelSpec> panels;
  std::vector<LegendSpec> legend;
  LineStyle hline_style;
  // Intervals shaded in PlotStyle::span_colour across every panel, over the grid and under the
  // curves, each at least 3 px wide (scaled) so that a 0.2 s pulse of a long run stays visible;
  // the label at the top of the first panel. They do not widen the time axis.
  std::vector<TimeSpan> spans;
};

Figure render_figure(const FigureSpec& spec, const PlotStyle& style);

}  // namespace auvtune::render
