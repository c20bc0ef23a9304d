#include "margins.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace auvtune::studies::analysis {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// C_row (zI - A)^-1 B_col for one input and one output.
Complex siso(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::RowVectorXd& c, Complex z) {
  Eigen::MatrixXcd M = -A.cast<Complex>();
  M.diagonal().array() += z;
  const Eigen::VectorXcd x = M.partialPivLu().solve(b.cast<Complex>());
  return (c.cast<Complex>() * x)(0);
}

// Bisection of f on [a, b] where f(a) and f(b) differ in sign; 60 halvings reach rounding.
double bisect(const std::function<double(double)>& f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 60; ++i) {
    const double m = std::sqrt(a * b);  // the grid is logarithmic: bisect in log w
    const double fm = f(m);
    if ((fm < 0.0) == (fa < 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
    if (b / a - 1.0 < 1e-13) break;
  }
  return std::sqrt(a * b);
}

double wrap180(double deg) {
  double x = std::fmod(deg + 180.0, 360.0);
  if (x <= 0.0) x += 360.0;
  return x - 180.0;
}

}  // namespace

LoopResponse axis_loop(const LinearLoop& l, int axis) {
  const Eigen::MatrixXd A_i = l.A - l.B.col(axis) * l.C.row(axis);
  const Eigen::VectorXd b = l.B.col(axis);
  const Eigen::RowVectorXd c = l.C.row(axis);
  const double T = l.T_c_s;
  return [A_i, b, c, T](double w) { return -siso(A_i, b, c, std::polar(1.0, w * T)); };
}

Eigen::Matrix3cd mimo_loop(const LinearLoop& l, double w_radps) {
  Eigen::MatrixXcd M = -(l.A - l.B * l.C).cast<Complex>();
  M.diagonal().array() += std::polar(1.0, w_radps * l.T_c_s);
  const Eigen::MatrixXcd X = M.partialPivLu().solve(l.B.cast<Complex>());
  return -(l.C.cast<Complex>() * X);
}

std::vector<double> log_grid(double lo, double hi, int n) {
  std::vector<double> w(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) w[i] = lo * std::pow(hi / lo, n > 1 ? double(i) / (n - 1) : 0.0);
  return w;
}

std::vector<double> unwrapped_phase_deg(const std::vector<Complex>& L) {
  std::vector<double> out(L.size());
  for (size_t i = 0; i < L.size(); ++i) {
    double p = std::arg(L[i]) * kDeg;
    if (i > 0) p += 360.0 * std::round((out[i - 1] - p) / 360.0);
    out[i] = p;
  }
  return out;
}

Margins margins_of(const LoopResponse& L, const std::vector<double>& w) {
  Margins m;
  std::vector<Complex> v(w.size());
  for (size_t i = 0; i < w.size(); ++i) v[i] = L(w[i]);
  const auto magnitude_minus_one = [&](double x) { return std::abs(L(x)) - 1.0; };
  const auto imaginary = [&](double x) { return L(x).imag(); };
  std::optional<double> min_delay;
  for (size_t i = 1; i < w.size(); ++i) {
    // Gain crossovers: |L| passes 1.
    if ((std::abs(v[i - 1]) - 1.0 < 0.0) != (std::abs(v[i]) - 1.0 < 0.0)) {
      const double wc = bisect(magnitude_minus_one, w[i - 1], w[i]);
      const double pm = wrap180(std::arg(L(wc)) * kDeg + 180.0);
      if (!m.phase_margin_deg || std::abs(pm) < std::abs(*m.phase_margin_deg)) {
        m.phase_margin_deg = pm;
        m.crossover_w_radps = wc;
      }
      const double dm = pm > 0.0 ? pm / kDeg / wc : 0.0;
      if (!min_delay || dm < *min_delay) min_delay = dm;
    }
    // Phase crossovers: L crosses the negative real axis (Im L changes sign with Re L < 0).
    if ((v[i - 1].imag() < 0.0) != (v[i].imag() < 0.0) && (v[i - 1].real() < 0.0 || v[i].real() < 0.0)) {
      const double wp = bisect(imaginary, w[i - 1], w[i]);
      const Complex at = L(wp);
      if (at.real() >= 0.0) continue;
      const double gm = -20.0 * std::log10(std::abs(at));
      if (gm >= 0.0 && (!m.gain_margin_db || gm < *m.gain_margin_db)) {
        m.gain_margin_db = gm;
        m.gain_margin_w_radps = wp;
      } else if (gm < 0.0 && (!m.gain_margin_low_db || gm > *m.gain_margin_low_db)) {
        m.gain_margin_low_db = gm;
        m.gain_margin_low_w_radps = wp;
      }
    }
  }
  m.delay_margin_s = min_delay;
  // The disk margin: the peak of |(1 - L)/(1 + L)| = |S - T| over the grid, refined by golden
  // section between the grid's neighbours of the peak.
  const auto ratio = [&](double x) {
    const Complex l = L(x);
    return std::abs((1.0 - l) / (1.0 + l));
  };
  size_t peak = 0;
  std::vector<double> r(w.size());
  for (size_t i = 0; i < w.size(); ++i) {
    r[i] = std::abs((1.0 - v[i]) / (1.0 + v[i]));
    if (r[i] > r[peak]) peak = i;
  }
  double a = std::log(w[peak > 0 ? peak - 1 : 0]), b = std::log(w[std::min(peak + 1, w.size() - 1)]);
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int i = 0; i < 80 && b - a > 1e-12; ++i) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if (ratio(std::exp(x1)) > ratio(std::exp(x2))) b = x2;
    else a = x1;
  }
  const double w_peak = std::exp(0.5 * (a + b));
  const double peak_ratio = std::max(ratio(w_peak), r[peak]);
  m.disk_w_radps = ratio(w_peak) >= r[peak] ? w_peak : w[peak];
  m.disk_alpha = 2.0 / peak_ratio;
  if (m.disk_alpha < 2.0)
    m.disk_gain_margin_db = 20.0 * std::log10((2.0 + m.disk_alpha) / (2.0 - m.disk_alpha));
  m.disk_phase_margin_deg = 2.0 * std::atan(m.disk_alpha / 2.0) * kDeg;
  return m;
}

}  // namespace auvtune::studies::analysis
