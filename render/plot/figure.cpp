#include "plot/figure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace auvtune::render {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Sizes in px at the 1200 x 900 reference (PlotStyle says why they scale).
struct Metrics {
  double s;  // scale
  int px(double reference_px) const {
    return std::max(1, static_cast<int>(std::lround(reference_px * s)));
  }
};

void check_style(const PlotStyle& st) {
  const auto bad = [](const std::string& what) {
    throw std::invalid_argument("PlotStyle: " + what);
  };
  // 16384 keeps width * height * 4 well inside memory and int arithmetic.
  if (st.width_px <= 0 || st.width_px > 16384) bad("width_px must be in 1..16384");
  if (st.height_px <= 0 || st.height_px > 16384) bad("height_px must be in 1..16384");
  if (st.run_colours.empty()) bad("run_colours is empty");
  for (double v : {st.title_px, st.label_px, st.tick_px, st.legend_px, st.line_width_px})
    if (!(v > 0.0 && v < 1000.0)) bad("text sizes and line_width_px must be in (0, 1000) px");
}

// Time covered by the finite samples of every curve. Times are non-decreasing
// (validate_trace), so the first and last finite values bound each series.
Range time_range(const FigureSpec& spec) {
  double lo = kInf, hi = -kInf;
  for (const auto& p : spec.panels) {
    for (const auto& c : p.curves) {
      for (double t : *c.t_s)
        if (std::isfinite(t)) {
          lo = std::min(lo, t);
          break;
        }
      for (auto it = c.t_s->rbegin(); it != c.t_s->rend(); ++it)
        if (std::isfinite(*it)) {
          hi = std::max(hi, *it);
          break;
        }
    }
  }
  if (!(lo <= hi)) return {0.0, 1.0};
  return padded_range(lo, hi, 0.0, 0.0);
}

Range value_range(const PanelSpec& p) {
  double lo = kInf, hi = -kInf;
  for (const auto& c : p.curves) {
    for (std::size_t i = 0; i < c.v.size(); ++i) {
      if (!std::isfinite(c.v[i]) || !std::isfinite((*c.t_s)[i])) continue;
      lo = std::min(lo, c.v[i]);
      hi = std::max(hi, c.v[i]);
    }
  }
  for (const auto& h : p.hlines) {
    lo = std::min(lo, h.v);
    hi = std::max(hi, h.v);
  }
  // 5 % headroom: a curve that reaches the extreme stays clear of the frame.
  return padded_range(lo, hi, p.min_span, 0.05);
}

void stroke(CoverageMask& mask, Image& img, const std::vector<std::vector<PointPx>>& lines,
            const LineStyle& ls, const Metrics& m) {
  const double w = ls.width_px * m.s;
  if (ls.dash_on_px > 0.0) {
    double phase = 0.0;
    for (const auto& l : lines)
      mask.dashed_polyline(l, w, ls.dash_on_px * m.s, ls.dash_off_px * m.s, phase);
  } else {
    for (const auto& l : lines) mask.polyline(l, w);
  }
  mask.composite(img, ls.colour);
}

// The pixel row or column that holds a continuous coordinate, for crisp 1 px grid lines.
int pixel_of(double c) { return static_cast<int>(std::floor(c)); }

}  // namespace

Figure render_figure(const FigureSpec& spec, const PlotStyle& st) {
  check_style(st);
  Font font(st.font_path);
  const Metrics m{std::max(0.25, std::min(st.width_px / 1200.0, st.height_px / 900.0))};
  const double title_px = st.title_px * m.s, label_px = st.label_px * m.s;
  const double tick_px = st.tick_px * m.s, legend_px = st.legend_px * m.s;
  const int W = st.width_px, H = st.height_px;

  Figure fig;
  fig.image = Image(W, H, st.background);
  Image& img = fig.image;
  CoverageMask mask(W, H);
  const auto text = [&](const std::string& s, double size, int x, int y, HAlign h, VAlign v) {
    const PixelBox b = font.draw(img, s, size, x, y, st.text_colour, h, v);
    fig.texts.push_back({s, b});
    return b;
  };

  // --- Vertical layout: title, legend row, panels, x tick labels, x label.
  const int pad = m.px(16), gap_tick_label = m.px(7), tick_len = m.px(7), frame = m.px(1);
  const int panel_gap = m.px(20);
  const Font::Extent title_e = font.measure(spec.title, title_px);
  const Font::Extent legend_e = font.measure("Xy", legend_px);
  const Font::Extent tick_e = font.measure("0", tick_px);
  const Font::Extent xlabel_e = font.measure(spec.x_label, label_px);
  const Font::Extent ylabel_e = font.measure("Xy_x", label_px);
  const int title_top = pad;
  const int legend_top = title_top + title_e.height_px() + m.px(8);
  const int legend_mid = legend_top + legend_e.height_px() / 2;
  const int panels_top = legend_top + legend_e.height_px() + m.px(16);
  const int panels_bottom =
      H - pad - xlabel_e.height_px() - m.px(4) - tick_e.height_px() - gap_tick_label - frame;
  const int n = static_cast<int>(spec.panels.size());
  const int panel_h = (panels_bottom - panels_top - panel_gap * (n - 1)) / std::max(1, n);
  if (panel_h < 20)
    throw std::invalid_argument("PlotStyle: height_px " + std::to_string(H) +
                                " leaves no room for the panels");

  // --- Scales and y ticks, which fix the left margin (the widest tick label).
  Range tr = time_range(spec);
  std::vector<Range> vr;
  std::vector<Ticks> yt;
  int widest_ytick = 0;
  for (const auto& p : spec.panels) {
    vr.push_back(value_range(p));
    yt.push_back(nice_ticks(vr.back().lo, vr.back().hi,
                            std::max(2, static_cast<int>(panel_h / (1.75 * tick_px)))));
    for (double v : yt.back().values)
      widest_ytick = std::max(widest_ytick,
                              font.measure(format_tick(v, yt.back().decimals), tick_px).width_px);
  }
  int widest_hline = 0;
  for (const auto& p : spec.panels)
    for (const auto& h : p.hlines)
      widest_hline = std::max(widest_hline, font.measure(h.label, tick_px).width_px);

  const int left = pad + ylabel_e.height_px() + m.px(12) + widest_ytick + gap_tick_label + frame;
  // The last x tick label is centred on the right edge: half of it must fit in the margin.
  int right = pad + font.measure(format_tick(tr.hi, 0), tick_px).width_px / 2 + frame;
  if (widest_hline > 0) right = std::max(right, pad + frame + m.px(8) + widest_hline);
  const int x0 = left, x1 = W - right;
  if (x1 - x0 < 20)
    throw std::invalid_argument("PlotStyle: width_px " + std::to_string(W) +
                                " leaves no room for the panels");
  const int x_tick_count = std::max(2, static_cast<int>((x1 - x0) / (3.6 * tick_px)));
  Ticks xt = nice_ticks(tr.lo, tr.hi, x_tick_count);
  // A 50 s run sampled at 1 kHz ends at 49.999 s: an axis that stops a hair short of a tick is
  // extended to it, so the time axis reads 0 ... 50 as the schedule does.
  if (!xt.values.empty()) {
    const double span = tr.hi - tr.lo;
    const double lo_tick = std::floor(tr.lo / xt.step + 1e-9) * xt.step;
    const double hi_tick = std::ceil(tr.hi / xt.step - 1e-9) * xt.step;
    if (tr.lo - lo_tick < 0.01 * span) tr.lo = lo_tick;
    if (hi_tick - tr.hi < 0.01 * span) tr.hi = hi_tick;
    xt = nice_ticks(tr.lo, tr.hi, x_tick_count);
  }

  // --- Title and legend, centred over the panels.
  const int centre_x = (x0 + x1) / 2;
  fig.title_box = text(spec.title, title_px, centre_x, title_top, HAlign::kCenter, VAlign::kTop);
  {
    const int swatch_w = m.px(44), swatch_gap = m.px(8), entry_gap = m.px(30);
    int total = 0;
    std::vector<int> label_w;
    for (const auto& e : spec.legend) {
      label_w.push_back(font.measure(e.label, legend_px).width_px);
      total += swatch_w + swatch_gap + label_w.back();
    }
    total += entry_gap * std::max(0, static_cast<int>(spec.legend.size()) - 1);
    int x = std::max(pad, centre_x - total / 2);
    for (std::size_t i = 0; i < spec.legend.size(); ++i) {
      const auto& e = spec.legend[i];
      LegendEntry le{e.label,
                     e.line.colour,
                     {x, legend_mid - m.px(6), x + swatch_w, legend_mid + m.px(6)},
                     {}};
      mask.set_clip(le.swatch);
      // The swatch line ends a line width short of the box, so its round caps stay inside.
      const double inset = e.line.width_px * m.s;
      stroke(mask, img, {{{x + inset, legend_mid + 0.5}, {x + swatch_w - inset, legend_mid + 0.5}}},
             e.line, m);
      le.text = text(e.label, legend_px, x + swatch_w + swatch_gap, legend_mid, HAlign::kLeft,
                     VAlign::kMiddle);
      fig.legend.push_back(le);
      x += swatch_w + swatch_gap + label_w[i] + entry_gap;
    }
  }

  // --- Panels.
  for (int k = 0; k < n; ++k) {
    const PanelSpec& p = spec.panels[k];
    PanelGeometry g;
    g.x0_px = x0;
    g.x1_px = x1;
    g.y0_px = panels_top + k * (panel_h + panel_gap);
    g.y1_px = g.y0_px + panel_h;
    g.t_min = tr.lo;
    g.t_max = tr.hi;
    g.v_min = vr[k].lo;
    g.v_max = vr[k].hi;
    const PixelBox box = g.box();

    // Grid under everything, 1 px, at the ticks.
    for (double t : xt.values) {
      const int c = std::clamp(pixel_of(g.x_of(t)), x0, x1 - 1);
      fill_rect(img, {c, g.y0_px, c + 1, g.y1_px}, st.grid_colour);
    }
    for (double v : yt[k].values) {
      const int r = std::clamp(pixel_of(g.y_of(v)), g.y0_px, g.y1_px - 1);
      fill_rect(img, {x0, r, x1, r + 1}, st.grid_colour);
    }

    // Marked intervals: the columns they cover, at least 3 px (scaled) from their start.
    std::vector<std::pair<int, int>> span_cols(spec.spans.size(), {0, 0});
    for (std::size_t i = 0; i < spec.spans.size(); ++i) {
      const TimeSpan& sp = spec.spans[i];
      if (!(std::isfinite(sp.t0_s) && std::isfinite(sp.t1_s))) continue;
      const double a = g.x_of(std::min(sp.t0_s, sp.t1_s)), b = g.x_of(std::max(sp.t0_s, sp.t1_s));
      const int c0 = std::max(pixel_of(a), x0);
      const int c1 = std::min(std::max(pixel_of(b), pixel_of(a) + m.px(3)), x1);
      if (c0 >= c1) continue;
      span_cols[i] = {c0, c1};
      fill_rect(img, {c0, g.y0_px, c1, g.y1_px}, st.span_colour);
    }

    mask.set_clip(box);
    for (const auto& c : p.curves) stroke(mask, img, decimate_columns(*c.t_s, c.v, g), c.line, m);
    for (const auto& h : p.hlines) {
      const double y = g.y_of(h.v);
      stroke(mask, img, {{{double(x0), y}, {double(x1), y}}}, spec.hline_style, m);
      text(h.label, tick_px, x1 + frame + m.px(8), pixel_of(y), HAlign::kLeft, VAlign::kMiddle);
    }
    // The spans' labels on top of the curves, at the top of the first panel: right of the span,
    // or left of it where the panel ends.
    if (k == 0)
      for (std::size_t i = 0; i < spec.spans.size(); ++i) {
        const auto [c0, c1] = span_cols[i];
        if (c0 >= c1 || spec.spans[i].label.empty()) continue;
        const std::string& l = spec.spans[i].label;
        const double size = 0.8 * tick_px;
        const int w = font.measure(l, size).width_px;
        const int gap = m.px(3);
        if (c1 + gap + w <= x1)
          text(l, size, c1 + gap, g.y0_px + m.px(4), HAlign::kLeft, VAlign::kTop);
        else if (c0 - gap - w >= x0)
          text(l, size, c0 - gap, g.y0_px + m.px(4), HAlign::kRight, VAlign::kTop);
      }

    // Frame just outside the data area, ticks pointing in.
    fill_rect(img, {x0 - frame, g.y0_px - frame, x1 + frame, g.y0_px}, st.text_colour);
    fill_rect(img, {x0 - frame, g.y1_px, x1 + frame, g.y1_px + frame}, st.text_colour);
    fill_rect(img, {x0 - frame, g.y0_px, x0, g.y1_px}, st.text_colour);
    fill_rect(img, {x1, g.y0_px, x1 + frame, g.y1_px}, st.text_colour);
    for (double t : xt.values) {
      const int c = std::clamp(pixel_of(g.x_of(t)), x0, x1 - 1);
      fill_rect(img, {c, g.y1_px - tick_len, c + frame, g.y1_px}, st.text_colour);
      fill_rect(img, {c, g.y0_px, c + frame, g.y0_px + tick_len}, st.text_colour);
    }
    // A y tick label may reach past its panel only by less than half the gap, so that the
    // labels of neighbouring panels never touch.
    const int label_lo = g.y0_px - panel_gap / 2 + 1, label_hi = g.y1_px + panel_gap / 2 - 1;
    for (double v : yt[k].values) {
      const int r = std::clamp(pixel_of(g.y_of(v)), g.y0_px, g.y1_px - 1);
      const std::string s = format_tick(v, yt[k].decimals);
      const Font::Extent e = font.measure(s, tick_px);
      const int half = e.height_px() / 2 + 1;
      fill_rect(img, {x0, r, x0 + tick_len, r + frame}, st.text_colour);
      fill_rect(img, {x1 - tick_len, r, x1, r + frame}, st.text_colour);
      if (r - half < label_lo || r + half > label_hi) continue;
      text(s, tick_px, x0 - frame - gap_tick_label, r, HAlign::kRight, VAlign::kMiddle);
    }
    const PixelBox yl = font.draw_vertical(img, p.y_label, label_px, pad + ylabel_e.height_px() / 2,
                                           (g.y0_px + g.y1_px) / 2, st.text_colour);
    fig.texts.push_back({p.y_label, yl});
    fig.panels.push_back(g);
  }

  // --- Time axis labels under the last panel.
  if (!fig.panels.empty()) {
    const PanelGeometry& g = fig.panels.back();
    const int top = g.y1_px + frame + gap_tick_label;
    for (double t : xt.values) {
      const std::string s = format_tick(t, xt.decimals);
      const int c = pixel_of(g.x_of(t));
      const int w = font.measure(s, tick_px).width_px;
      if (c - w / 2 < 0 || c + w - w / 2 > W) continue;
      text(s, tick_px, c, top, HAlign::kCenter, VAlign::kTop);
    }
    text(spec.x_label, label_px, centre_x, top + tick_e.height_px() + m.px(4), HAlign::kCenter,
         VAlign::kTop);
  }
  return fig;
}

}  // namespace auvtune::render
