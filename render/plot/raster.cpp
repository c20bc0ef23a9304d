#include "plot/raster.hpp"

#include <algorithm>
#include <cmath>

namespace auvtune::render {

void blend(Image& img, int x, int y, Rgba c, float coverage) {
  if (!img.contains(x, y) || !(coverage > 0.0f)) return;
  const float a = std::min(coverage, 1.0f);
  std::uint8_t* p = img.rgba.data() + (static_cast<std::size_t>(y) * img.width + x) * 4;
  const auto mix = [a](std::uint8_t dst, std::uint8_t src) {
    return static_cast<std::uint8_t>(std::lround(dst + (float(src) - float(dst)) * a));
  };
  p[0] = mix(p[0], c.r);
  p[1] = mix(p[1], c.g);
  p[2] = mix(p[2], c.b);
  p[3] = mix(p[3], c.a);
}

void fill_rect(Image& img, const PixelBox& box, Rgba c) {
  const int x0 = std::max(box.x0, 0), x1 = std::min(box.x1, img.width);
  const int y0 = std::max(box.y0, 0), y1 = std::min(box.y1, img.height);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) img.set(x, y, c);
}

CoverageMask::CoverageMask(int width_px, int height_px)
    : width_px_(width_px),
      height_px_(height_px),
      coverage_(static_cast<std::size_t>(width_px) * height_px, 0.0f),
      clip_{0, 0, width_px, height_px},
      dirty_{width_px, height_px, 0, 0} {}

void CoverageMask::set_clip(const PixelBox& clip) {
  clip_ = {std::max(clip.x0, 0), std::max(clip.y0, 0), std::min(clip.x1, width_px_),
           std::min(clip.y1, height_px_)};
}

void CoverageMask::line(PointPx a, PointPx b, double width_px) {
  if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y))
    return;
  const double reach = 0.5 * width_px + 0.5;  // beyond this distance a pixel gets nothing
  // Clamp before converting so that a far-off point cannot overflow the int conversion.
  const auto lo = [](double v, int bound) {
    return static_cast<int>(std::floor(std::max(v, double(bound) - 1.0)));
  };
  const auto hi = [](double v, int bound) {
    return static_cast<int>(std::ceil(std::min(v, double(bound) + 1.0)));
  };
  const int x0 = std::max(clip_.x0, lo(std::min(a.x, b.x) - reach, clip_.x0));
  const int x1 = std::min(clip_.x1, hi(std::max(a.x, b.x) + reach, clip_.x1));
  const int y0 = std::max(clip_.y0, lo(std::min(a.y, b.y) - reach, clip_.y0));
  const int y1 = std::min(clip_.y1, hi(std::max(a.y, b.y) + reach, clip_.y1));
  if (x1 <= x0 || y1 <= y0) return;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double len2 = dx * dx + dy * dy;
  const double inv_len2 = len2 > 1e-12 ? 1.0 / len2 : 0.0;
  const double reach2 = reach * reach;
  for (int y = y0; y < y1; ++y) {
    const double py = y + 0.5 - a.y;
    float* row = coverage_.data() + static_cast<std::size_t>(y) * width_px_;
    for (int x = x0; x < x1; ++x) {
      const double px = x + 0.5 - a.x;
      const double t = std::clamp((px * dx + py * dy) * inv_len2, 0.0, 1.0);
      const double ex = px - t * dx, ey = py - t * dy;
      const double d2 = ex * ex + ey * ey;
      if (d2 >= reach2) continue;
      const float c = static_cast<float>(std::min(reach - std::sqrt(d2), 1.0));
      row[x] = std::max(row[x], c);
    }
  }
  dirty_ = {std::min(dirty_.x0, x0), std::min(dirty_.y0, y0), std::max(dirty_.x1, x1),
            std::max(dirty_.y1, y1)};
}

void CoverageMask::polyline(std::span<const PointPx> pts, double width_px) {
  if (pts.size() == 1) line(pts[0], pts[0], width_px);  // a lone sample is still a dot
  for (std::size_t i = 1; i < pts.size(); ++i) line(pts[i - 1], pts[i], width_px);
}

void CoverageMask::dashed_polyline(std::span<const PointPx> pts, double width_px, double on_px,
                                   double off_px, double& phase_px) {
  if (!(on_px > 0.0) || !(off_px >= 0.0)) return;
  const double period = on_px + off_px;
  // The position inside the pattern is set exactly at every dash boundary rather than summed,
  // so rounding can never leave a zero-length step that loops for ever.
  double pos = std::fmod(phase_px, period);
  if (!(pos >= 0.0 && pos < period)) pos = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const PointPx a = pts[i - 1], b = pts[i];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (!std::isfinite(len) || len <= 0.0) continue;
    double s = 0.0;  // distance walked along this segment
    for (;;) {
      const bool on = pos < on_px;
      const double to_boundary = (on ? on_px : period) - pos;
      const bool segment_ends = len - s <= to_boundary;
      const double step = segment_ends ? len - s : to_boundary;
      if (on) {
        const double u0 = s / len, u1 = (s + step) / len;
        line({a.x + u0 * (b.x - a.x), a.y + u0 * (b.y - a.y)},
             {a.x + u1 * (b.x - a.x), a.y + u1 * (b.y - a.y)}, width_px);
      }
      if (segment_ends) {
        pos += step;
        if (pos >= period) pos = 0.0;
        break;
      }
      s += step;
      pos = on ? on_px : 0.0;
    }
  }
  phase_px = pos;
}

void CoverageMask::composite(Image& img, Rgba c) {
  for (int y = dirty_.y0; y < dirty_.y1; ++y) {
    float* row = coverage_.data() + static_cast<std::size_t>(y) * width_px_;
    for (int x = dirty_.x0; x < dirty_.x1; ++x) {
      if (row[x] > 0.0f) {
        blend(img, x, y, c, row[x]);
        row[x] = 0.0f;
      }
    }
  }
  dirty_ = {width_px_, height_px_, 0, 0};
}

}  // namespace auvtune::render
