#include "plot/chart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace auvtune::render {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Scale {
  double s;
  int px(double reference_px) const {
    return std::max(1, static_cast<int>(std::lround(reference_px * s)));
  }
};

// A value in axis coordinates, or NaN where the axis cannot show it.
double axis_of(double v, bool log) {
  if (!std::isfinite(v)) return std::nan("");
  if (!log) return v;
  return v > 0.0 ? std::log10(v) : std::nan("");
}

struct AxisTicks {
  std::vector<double> major;  // axis coordinates, labelled
  std::vector<std::string> labels;
  std::vector<double> minor;  // log axes: 2..9 times each decade, unlabelled
};

AxisTicks linear_ticks(double lo, double hi, int max_count) {
  const Ticks t = nice_ticks(lo, hi, max_count);
  AxisTicks a;
  for (double v : t.values) {
    a.major.push_back(v);
    a.labels.push_back(format_tick(v, t.decimals));
  }
  return a;
}

// Decades; where fewer than three fall inside, 2 and 5 times them too, so an axis spanning a
// factor of three (or of fifty, 0.1 to 5) still has labels across it.
AxisTicks log_ticks(double lo, double hi) {
  AxisTicks a;
  const double eps = 1e-9;
  const int k0 = static_cast<int>(std::floor(lo)), k1 = static_cast<int>(std::ceil(hi));
  std::vector<double> decades;
  for (int k = k0; k <= k1; ++k)
    if (k >= lo - eps && k <= hi + eps) decades.push_back(k);
  const bool sparse = decades.size() < 3;
  for (int k = k0; k <= k1; ++k)
    for (int m = 1; m <= 9; ++m) {
      const double c = k + std::log10(static_cast<double>(m));
      if (c < lo - eps || c > hi + eps) continue;
      if (m == 1 || (sparse && (m == 2 || m == 5))) {
        a.major.push_back(c);
        a.labels.push_back(format_decade(m * std::pow(10.0, k)));
      } else {
        a.minor.push_back(c);
      }
    }
  return a;
}

Range data_range(const ChartSpec& spec, bool x_axis) {
  const bool log = x_axis ? spec.log_x : spec.log_y;
  double lo = kInf, hi = -kInf;
  for (const auto& s : spec.series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      const double ax = axis_of(s.x[i], spec.log_x), ay = axis_of(s.y[i], spec.log_y);
      if (std::isnan(ax) || std::isnan(ay)) continue;
      const double v = x_axis ? ax : ay;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!(lo <= hi)) return {0.0, 1.0};  // nothing to show: an empty unit (or decade) box
  // A log axis shows at least a factor of two; a linear one pads a single value to +-50 %.
  return padded_range(lo, hi, log ? std::log10(2.0) : 0.0, 0.05);
}

void check(const ChartSpec& spec, const PlotStyle& st) {
  if (st.width_px <= 0 || st.width_px > 16384)
    throw std::invalid_argument("PlotStyle: width_px must be in 1..16384");
  if (st.height_px <= 0 || st.height_px > 16384)
    throw std::invalid_argument("PlotStyle: height_px must be in 1..16384");
  for (double v : {st.title_px, st.label_px, st.tick_px, st.legend_px})
    if (!(v > 0.0 && v < 1000.0))
      throw std::invalid_argument("PlotStyle: text sizes must be in (0, 1000) px");
  for (size_t k = 0; k < spec.series.size(); ++k) {
    const auto& s = spec.series[k];
    const std::string name =
        "chart series " + std::to_string(k) + (s.label.empty() ? "" : " (" + s.label + ")");
    if (s.x.size() != s.y.size())
      throw std::invalid_argument(name + ": x has " + std::to_string(s.x.size()) +
                                  " values and y " + std::to_string(s.y.size()));
    if (!s.point_labels.empty() && s.point_labels.size() != s.x.size())
      throw std::invalid_argument(name + ": point_labels has " +
                                  std::to_string(s.point_labels.size()) + " entries for " +
                                  std::to_string(s.x.size()) + " points");
    if (!(s.marker_px > 0.0 && s.marker_px < 100.0) ||
        !(s.line_width_px > 0.0 && s.line_width_px < 100.0))
      throw std::invalid_argument(name + ": marker_px and line_width_px must be in (0, 100) px");
  }
}

void mark(CoverageMask& mask, PointPx p, Marker m, double r, double w) {
  switch (m) {
    case Marker::kDisc:
      mask.line(p, p, 2.0 * r);  // a capsule of no length is a disc
      break;
    case Marker::kRing: {
      constexpr int kSides = 24;
      std::vector<PointPx> ring;
      for (int i = 0; i <= kSides; ++i) {
        const double a = 2.0 * std::numbers::pi * i / kSides;
        ring.push_back({p.x + r * std::cos(a), p.y + r * std::sin(a)});
      }
      mask.polyline(ring, w);
      break;
    }
    case Marker::kCross: {
      const double d = r * 0.8;
      mask.line({p.x - d, p.y - d}, {p.x + d, p.y + d}, w);
      mask.line({p.x - d, p.y + d}, {p.x + d, p.y - d}, w);
      break;
    }
  }
}

int pixel(double c) { return static_cast<int>(std::floor(c)); }

}  // namespace

std::string format_decade(double v) {
  char buf[32];
  const double e = std::log10(std::abs(v));
  if (v != 0.0 && (e >= 4.0 - 1e-9 || e < -2.0 - 1e-9)) {
    // 1e4, 2e-3: shorter than 10000 or 0.002 on a crowded axis.
    std::snprintf(buf, sizeof buf, "%.0e", v);
    std::string s(buf);
    const size_t at = s.find('e');
    std::string mant = s.substr(0, at), ex = s.substr(at + 1);
    const bool neg = ex[0] == '-';
    ex = ex.substr(1);
    ex.erase(0, std::min(ex.find_first_not_of('0'), ex.size() - 1));
    return mant + "e" + (neg ? "\u2212" : "") + ex;
  }
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

PointPx Chart::pixel_of(double x, double y) const {
  const PanelGeometry& g = figure.panels.at(0);
  return {g.x_of(axis_of(x, log_x)), g.y_of(axis_of(y, log_y))};
}

Chart plot_chart(const ChartSpec& spec, const PlotStyle& st) {
  check(spec, st);
  Font font(st.font_path);
  const Scale m{std::max(0.25, std::min(st.width_px / 1200.0, st.height_px / 900.0))};
  const double title_px = st.title_px * m.s, label_px = st.label_px * m.s;
  const double tick_px = st.tick_px * m.s, legend_px = st.legend_px * m.s;
  const int W = st.width_px, H = st.height_px;

  Chart chart;
  chart.log_x = spec.log_x;
  chart.log_y = spec.log_y;
  Figure& fig = chart.figure;
  fig.image = Image(W, H, st.background);
  Image& img = fig.image;
  CoverageMask mask(W, H);
  const auto text = [&](const std::string& s, double size, int x, int y, HAlign h, VAlign v) {
    const PixelBox b = font.draw(img, s, size, x, y, st.text_colour, h, v);
    fig.texts.push_back({s, b});
    return b;
  };

  // --- Layout: title, legend row, the panel, x tick labels, x label; y label and ticks left.
  const int pad = m.px(16), gap = m.px(7), tick_len = m.px(7), frame = m.px(1);
  const Font::Extent title_e = font.measure(spec.title, title_px);
  const Font::Extent legend_e = font.measure("Xy", legend_px);
  const Font::Extent tick_e = font.measure("0", tick_px);
  const Font::Extent xlabel_e = font.measure(spec.x_label, label_px);
  const Font::Extent ylabel_e = font.measure("Xy_x", label_px);
  bool any_legend = false;
  for (const auto& s : spec.series) any_legend = any_legend || !s.label.empty();
  const int title_top = pad;
  const int legend_top = title_top + title_e.height_px() + m.px(8);
  const int legend_mid = legend_top + legend_e.height_px() / 2;
  const int y0 = (any_legend ? legend_top + legend_e.height_px() : legend_top) + m.px(16);
  const int y1 = H - pad - xlabel_e.height_px() - m.px(4) - tick_e.height_px() - gap - frame;
  if (y1 - y0 < 20)
    throw std::invalid_argument("PlotStyle: height_px " + std::to_string(H) +
                                " leaves no room for the panel");

  const Range xr = data_range(spec, true), yr = data_range(spec, false);
  const AxisTicks yt =
      spec.log_y
          ? log_ticks(yr.lo, yr.hi)
          : linear_ticks(yr.lo, yr.hi, std::max(2, static_cast<int>((y1 - y0) / (2.5 * tick_px))));
  int widest_ytick = 0;
  for (const auto& l : yt.labels)
    widest_ytick = std::max(widest_ytick, font.measure(l, tick_px).width_px);
  const int x0 = pad + ylabel_e.height_px() + m.px(12) + widest_ytick + gap + frame;
  const int x1 = W - pad - m.px(40) - frame;  // room for the last x tick label and point labels
  if (x1 - x0 < 20)
    throw std::invalid_argument("PlotStyle: width_px " + std::to_string(W) +
                                " leaves no room for the panel");
  const AxisTicks xt =
      spec.log_x
          ? log_ticks(xr.lo, xr.hi)
          : linear_ticks(xr.lo, xr.hi, std::max(2, static_cast<int>((x1 - x0) / (4.5 * tick_px))));

  PanelGeometry g;
  g.x0_px = x0, g.x1_px = x1, g.y0_px = y0, g.y1_px = y1;
  g.t_min = xr.lo, g.t_max = xr.hi, g.v_min = yr.lo, g.v_max = yr.hi;
  fig.panels.push_back(g);
  const PixelBox box = g.box();

  // --- Title and legend, centred over the panel.
  const int centre_x = (x0 + x1) / 2;
  fig.title_box = text(spec.title, title_px, centre_x, title_top, HAlign::kCenter, VAlign::kTop);
  {
    const int swatch_w = m.px(44), swatch_gap = m.px(8), entry_gap = m.px(30);
    int total = 0;
    std::vector<int> widths;
    for (const auto& s : spec.series) {
      if (s.label.empty()) continue;
      widths.push_back(font.measure(s.label, legend_px).width_px);
      total += swatch_w + swatch_gap + widths.back() + entry_gap;
    }
    int x = std::max(pad, centre_x - (total - entry_gap) / 2);
    size_t k = 0;
    for (const auto& s : spec.series) {
      if (s.label.empty()) continue;
      LegendEntry le{
          s.label, s.colour, {x, legend_mid - m.px(8), x + swatch_w, legend_mid + m.px(8)}, {}};
      mask.set_clip(le.swatch);
      const double mid_y = legend_mid + 0.5;
      if (s.line) {
        const double inset = s.line_width_px * m.s;
        mask.line({x + inset, mid_y}, {x + swatch_w - inset, mid_y}, s.line_width_px * m.s);
      }
      if (s.marker)
        mark(mask, {x + swatch_w / 2.0, mid_y}, *s.marker, s.marker_px * m.s, 1.5 * m.s);
      mask.composite(img, s.colour);
      le.text = text(s.label, legend_px, x + swatch_w + swatch_gap, legend_mid, HAlign::kLeft,
                     VAlign::kMiddle);
      fig.legend.push_back(le);
      x += swatch_w + swatch_gap + widths[k++] + entry_gap;
    }
  }

  // --- Grid under the data, 1 px at the labelled ticks.
  for (double t : xt.major) {
    const int c = std::clamp(pixel(g.x_of(t)), x0, x1 - 1);
    fill_rect(img, {c, y0, c + 1, y1}, st.grid_colour);
  }
  for (double v : yt.major) {
    const int r = std::clamp(pixel(g.y_of(v)), y0, y1 - 1);
    fill_rect(img, {x0, r, x1, r + 1}, st.grid_colour);
  }

  // --- Series: lines first, then marks, each series composited once in its colour.
  mask.set_clip(box);
  for (const auto& s : spec.series) {
    std::vector<PointPx> pts;
    std::vector<size_t> index;
    for (size_t i = 0; i < s.x.size(); ++i) {
      const double ax = axis_of(s.x[i], spec.log_x), ay = axis_of(s.y[i], spec.log_y);
      if (std::isnan(ax) || std::isnan(ay)) continue;
      pts.push_back({g.x_of(ax), g.y_of(ay)});
      index.push_back(i);
    }
    if (s.line && pts.size() > 1) {
      std::vector<PointPx> path;
      for (size_t i = 0; i < pts.size(); ++i) {
        if (s.steps && i > 0) path.push_back({pts[i].x, pts[i - 1].y});
        path.push_back(pts[i]);
      }
      mask.polyline(path, s.line_width_px * m.s);
    }
    if (s.marker)
      for (const auto& p : pts) mark(mask, p, *s.marker, s.marker_px * m.s, 1.5 * m.s);
    mask.composite(img, s.colour);
    if (!s.point_labels.empty())
      for (size_t k = 0; k < pts.size(); ++k) {
        const int off = static_cast<int>(std::lround(s.marker_px * m.s)) + m.px(3);
        text(s.point_labels[index[k]], 0.85 * tick_px, pixel(pts[k].x) + off, pixel(pts[k].y) - off,
             HAlign::kLeft, VAlign::kBottom);
      }
    chart.points.push_back(std::move(pts));
  }

  // --- Frame, ticks pointing in, tick labels.
  fill_rect(img, {x0 - frame, y0 - frame, x1 + frame, y0}, st.text_colour);
  fill_rect(img, {x0 - frame, y1, x1 + frame, y1 + frame}, st.text_colour);
  fill_rect(img, {x0 - frame, y0, x0, y1}, st.text_colour);
  fill_rect(img, {x1, y0, x1 + frame, y1}, st.text_colour);
  const auto x_tick = [&](double t, int len) {
    const int c = std::clamp(pixel(g.x_of(t)), x0, x1 - 1);
    fill_rect(img, {c, y1 - len, c + frame, y1}, st.text_colour);
    fill_rect(img, {c, y0, c + frame, y0 + len}, st.text_colour);
  };
  const auto y_tick = [&](double v, int len) {
    const int r = std::clamp(pixel(g.y_of(v)), y0, y1 - 1);
    fill_rect(img, {x0, r, x0 + len, r + frame}, st.text_colour);
    fill_rect(img, {x1 - len, r, x1, r + frame}, st.text_colour);
  };
  for (double t : xt.minor) x_tick(t, tick_len / 2);
  for (double v : yt.minor) y_tick(v, tick_len / 2);
  for (size_t i = 0; i < yt.major.size(); ++i) {
    y_tick(yt.major[i], tick_len);
    const int r = std::clamp(pixel(g.y_of(yt.major[i])), y0, y1 - 1);
    text(yt.labels[i], tick_px, x0 - frame - gap, r, HAlign::kRight, VAlign::kMiddle);
  }
  const int label_top = y1 + frame + gap;
  for (size_t i = 0; i < xt.major.size(); ++i) {
    x_tick(xt.major[i], tick_len);
    const int c = pixel(g.x_of(xt.major[i]));
    const int w = font.measure(xt.labels[i], tick_px).width_px;
    if (c - w / 2 < 0 || c + w - w / 2 > W) continue;
    text(xt.labels[i], tick_px, c, label_top, HAlign::kCenter, VAlign::kTop);
  }
  text(spec.x_label, label_px, centre_x, label_top + tick_e.height_px() + m.px(4), HAlign::kCenter,
       VAlign::kTop);
  const PixelBox yl = font.draw_vertical(
      img, spec.y_label, label_px, pad + ylabel_e.height_px() / 2, (y0 + y1) / 2, st.text_colour);
  fig.texts.push_back({spec.y_label, yl});
  return chart;
}

}  // namespace auvtune::render
