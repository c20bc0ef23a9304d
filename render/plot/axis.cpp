#include "plot/axis.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace auvtune::render {

Ticks nice_ticks(double lo, double hi, int max_count) {
  Ticks t;
  const double span = hi - lo;
  if (!(span > 0.0) || !std::isfinite(span) || max_count < 1) return t;
  const double raw = span / max_count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  t.step = 10.0 * mag;
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * mag >= raw * (1.0 - 1e-9)) {
      t.step = m * mag;
      break;
    }
  }
  t.decimals = std::max(0, static_cast<int>(-std::floor(std::log10(t.step) + 1e-9)));
  // Tick k is k * step (not a running sum), so 0 lands on 0 exactly.
  const double eps = 1e-9 * t.step;
  for (double k = std::ceil((lo - eps) / t.step); k * t.step <= hi + eps; k += 1.0)
    t.values.push_back(std::abs(k) < 0.5 ? 0.0 : k * t.step);
  return t;
}

std::string format_tick(double v, int decimals) {
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", std::clamp(decimals, 0, 12), std::abs(v));
  std::string s(buf.data());
  // A value that prints as zero is zero, whatever its sign.
  const bool zero = s.find_first_not_of("0.") == std::string::npos;
  return (v < 0.0 && !zero) ? "\u2212" + s : s;
}

Range padded_range(double lo, double hi, double min_span, double pad) {
  if (!(lo <= hi) || !std::isfinite(lo) || !std::isfinite(hi)) return {-1.0, 1.0};
  if (hi - lo < min_span) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_span;
    hi = mid + 0.5 * min_span;
  }
  if (!(hi > lo)) {  // min_span 0 and constant data
    const double half = std::max(1.0, std::abs(lo)) * 0.5;
    lo -= half;
    hi += half;
  }
  const double p = pad * (hi - lo);
  return {lo - p, hi + p};
}

std::vector<std::vector<PointPx>> decimate_columns(std::span<const double> t_s,
                                                   std::span<const double> v,
                                                   const PanelGeometry& g) {
  std::vector<std::vector<PointPx>> out;
  std::vector<PointPx> cur;
  const std::size_t n = std::min(t_s.size(), v.size());
  bool open = false;
  double col = 0.0;
  std::size_t first = 0, last = 0, lo = 0, hi = 0;
  const auto flush = [&] {
    if (!open) return;
    std::array<std::size_t, 4> idx{first, lo, hi, last};
    std::sort(idx.begin(), idx.end());
    for (std::size_t k = 0; k < idx.size(); ++k)
      if (k == 0 || idx[k] != idx[k - 1]) cur.push_back({g.x_of(t_s[idx[k]]), g.y_of(v[idx[k]])});
    open = false;
  };
  const auto end_polyline = [&] {
    flush();
    if (!cur.empty()) out.push_back(std::move(cur));
    cur.clear();
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(t_s[i]) || !std::isfinite(v[i])) {
      end_polyline();
      continue;
    }
    const double c = std::floor(g.x_of(t_s[i]));
    if (!open || c != col) {
      flush();
      open = true;
      col = c;
      first = last = lo = hi = i;
      continue;
    }
    last = i;
    if (v[i] < v[lo]) lo = i;
    if (v[i] > v[hi]) hi = i;
  }
  end_polyline();
  return out;
}

}  // namespace auvtune::render
