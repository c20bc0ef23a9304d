// From data to pixels: a panel's mapping, its ticks, and the per-column decimation that keeps a
// 50,000-sample curve fast to draw without losing its spikes.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "plot/font.hpp"
#include "plot/raster.hpp"

namespace auvtune::render {

// One panel's data area and scales. The data area is the pixels [x0_px, x1_px) x [y0_px, y1_px);
// the frame is drawn just outside it. x_of and y_of give continuous pixel coordinates (pixel
// column c covers [c, c+1)), so the pixel holding a point is (floor(x_of(t)), floor(y_of(v))).
struct PanelGeometry {
  int x0_px = 0, x1_px = 0, y0_px = 0, y1_px = 0;
  double t_min = 0.0, t_max = 1.0;  // s, at x0_px and x1_px
  double v_min = 0.0, v_max = 1.0;  // display unit of the panel (deg, rad/s, N m), at y1_px, y0_px

  double x_of(double t) const { return x0_px + (t - t_min) / (t_max - t_min) * (x1_px - x0_px); }
  double y_of(double v) const { return y1_px - (v - v_min) / (v_max - v_min) * (y1_px - y0_px); }
  PixelBox box() const { return {x0_px, y0_px, x1_px, y1_px}; }
  bool contains(int x, int y) const { return box().contains(x, y); }
};

// Tick values at a 1-2-5 step (1, 2 or 5 times a power of ten) inside [lo, hi].
struct Ticks {
  double step = 1.0;
  int decimals = 0;  // digits after the point that show the step exactly
  std::vector<double> values;
};
// The smallest 1-2-5 step that gives at most `max_count` intervals over [lo, hi]. A degenerate
// or non-finite range gives no ticks rather than an endless loop.
Ticks nice_ticks(double lo, double hi, int max_count);
// "12.5", "0", and a true minus sign (U+2212) for negatives, as typeset figures have it.
std::string format_tick(double v, int decimals);

// A display range for data in [lo, hi]: widened to at least `min_span` about its centre, then
// padded by `pad` of the span on each side. No finite data ([+inf, -inf]) gives [-1, 1].
struct Range {
  double lo = 0.0, hi = 1.0;
};
Range padded_range(double lo, double hi, double min_span, double pad);

// The samples (t, v) of one curve in pixels, split into polylines at every non-finite sample,
// keeping per pixel column only the first, lowest, highest and last sample, in time order
// (the "M4" reduction): drawn with lines, that is the same picture as all the samples, spikes
// included, with at most four points per column.
std::vector<std::vector<PointPx>> decimate_columns(std::span<const double> t_s,
                                                   std::span<const double> v,
                                                   const PanelGeometry& g);

}  // namespace auvtune::render
