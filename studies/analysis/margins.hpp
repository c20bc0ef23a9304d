// Frequency responses of the linearised loop and their stability margins (issue 14): the loop
// broken at the actuators, one axis at a time with the other two closed (the classical
// loop-at-a-time margins) and all three at once (the MIMO return difference I + L).
#pragma once

#include <complex>
#include <functional>
#include <optional>
#include <vector>

#include "linearize.hpp"

namespace auvtune::studies::analysis {

using Complex = std::complex<double>;

// A loop transfer L(w) at the angular frequency w (rad/s), negative-feedback convention: the
// closed loop is stable with margin when 1 + L stays away from 0.
using LoopResponse = std::function<Complex(double w_radps)>;

// L_i of axis i (0 roll, 1 pitch, 2 yaw) at z = e^{j w T_c}: -C_i (zI - A_i)^-1 B_i with
// A_i = A - B_i C_i, the other axes' loops closed.
LoopResponse axis_loop(const LinearLoop& l, int axis);
// The 3 x 3 L(w) = -C (zI - (A - B C))^-1 B with every axis broken.
Eigen::Matrix3cd mimo_loop(const LinearLoop& l, double w_radps);

struct Margins {
  // Gain margin: the factor (dB) that brings |L| to 1 where the phase is -180 deg. Upward
  // (> 0 dB) and, for a conditionally stable loop, downward (< 0 dB); none: infinite.
  std::optional<double> gain_margin_db, gain_margin_w_radps;
  std::optional<double> gain_margin_low_db, gain_margin_low_w_radps;
  // Phase margin at the gain crossover |L| = 1 with the smallest margin; none: |L| never 1.
  std::optional<double> phase_margin_deg, crossover_w_radps;
  // The extra delay that closes the phase margin: min over crossovers of PM / w_c (0 when some
  // phase margin is already negative); none without a crossover.
  std::optional<double> delay_margin_s;
  // The symmetric (balanced, skew 0) disk margin of Seiler, Packard and Gahinet (2020):
  // alpha = 2 / max_w |(1 - L) / (1 + L)|, the gain range [(2 - alpha)/(2 + alpha), (2 + alpha)/
  // (2 - alpha)] and the phase +-2 atan(alpha / 2) that the loop tolerates at once.
  double disk_alpha = 0.0;
  double disk_w_radps = 0.0;
  std::optional<double> disk_gain_margin_db;  // none when alpha >= 2 (any gain increase)
  double disk_phase_margin_deg = 0.0;
};

// The margins of L on a log grid of w (rad/s, increasing), each crossing refined by bisection
// and the disk margin's peak by golden section on L itself.
Margins margins_of(const LoopResponse& L, const std::vector<double>& w_radps);

// n points log-spaced over [w_lo, w_hi].
std::vector<double> log_grid(double w_lo_radps, double w_hi_radps, int n);

// Phase in degrees along a grid, unwrapped so that it moves by less than 180 deg per point.
std::vector<double> unwrapped_phase_deg(const std::vector<Complex>& L);

}  // namespace auvtune::studies::analysis
