// An x-y chart of points and lines on one panel, for data that is not a time series: a tune's
// convergence (objective per evaluation) and a Pareto front (one term against another). Same
// style, fonts and Figure record as the paper's figures, so the same pixel tests apply.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "plot/plot.hpp"

namespace auvtune::render {

enum class Marker { kDisc, kRing, kCross };

struct ChartSeries {
  std::string label;         // legend entry; empty: none
  std::vector<double> x, y;  // same length; a non-finite value (or <= 0 on a log axis) is skipped
  Rgba colour;
  std::optional<Marker> marker;  // a mark at each point
  double marker_px = 5.0;        // radius at 1200 x 900, scaled
  bool line = false;             // the points joined in order
  // Joined as a staircase (across, then up or down): a best-so-far holds its value until the next
  // improvement, and a sloped line between improvements would show values it never had.
  bool steps = false;
  double line_width_px = 2.0;
  std::vector<std::string> point_labels;  // empty, or one per point (drawn above-right of it)
};

struct ChartSpec {
  std::string title;
  std::string x_label, y_label;  // markup, with units
  // Decades on the axis: for costs spanning orders of magnitude (a penalty of 5 s beside 0.1 s).
  bool log_x = false, log_y = false;
  std::vector<ChartSeries> series;  // in drawing order
};

struct Chart {
  Figure figure;  // panels[0]'s t/v are axis coordinates: log10 of the value on a log axis
  bool log_x = false, log_y = false;
  // Per series, the pixel centre of every point drawn (the skipped ones left out), in order.
  std::vector<std::vector<PointPx>> points;
  PointPx pixel_of(double x, double y) const;  // the data point's continuous pixel position
};

// Throws std::invalid_argument for mismatched lengths (naming the series), a bad style field or
// a size that leaves no room for the panel; FontError when the font cannot be read. No drawable
// point at all still gives the frame and axes ([0, 1] or one decade).
Chart plot_chart(const ChartSpec& spec, const PlotStyle& style = {});

// A tick label of a log axis: 0.01, 0.1, 1, 10, 100, 1000, then 1e4 and up (and 1e-3 and down).
std::string format_decade(double value);

}  // namespace auvtune::render
