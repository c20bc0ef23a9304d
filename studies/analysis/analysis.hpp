// `auvtune analyze` as a library (issue 14): the operating point, the linearised loop, its
// poles, the loop transfers per axis with their margins, the MIMO return difference, and the
// frequency response measured on the nonlinear engine beside the linear one. The server's
// GET /api/analysis and the report call the same function.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "injection.hpp"
#include "io/config_json.hpp"
#include "margins.hpp"
#include "operating_point.hpp"

namespace auvtune::studies::analysis {

struct AnalysisSpec {
  Config config;                // the controller to analyse is config.controller
  OperatingPointSpec op;
  int bode_points = 400;        // log-spaced, from w_min to just below the Nyquist frequency
  double w_min_radps = 1e-3;
  // The simulated frequency response: none when `simulate` is off; the frequencies (Hz) per
  // axis, or, when empty, 5 around each axis's crossover.
  bool simulate = true;
  std::vector<double> sim_frequencies_hz;
  double sim_amplitude_Nm = 0.2;
};

// The same checks as the command line's: the field named, the valid range; throws ConfigError.
void check_spec(const AnalysisSpec& s);

struct AxisLoop {
  std::string axis;             // roll, pitch, yaw
  Margins margins;
  bool saturated = false;       // the command is clipped at the operating point: L is 0 here
  bool no_authority = false;    // the actuators produce no torque about this axis: L is 0
  bool open() const { return saturated || no_authority; }  // no loop gain: no margins
  std::vector<double> w_radps, magnitude_db, phase_deg;  // the Bode data (phase unwrapped)
};

struct SimulatedPoint {
  std::string axis;
  double frequency_hz = 0.0;
  double magnitude_db = 0.0, phase_deg = 0.0;           // measured on the engine
  double linear_magnitude_db = 0.0, linear_phase_deg = 0.0;  // the linearisation's
  bool agrees = false;          // within 1 dB and 5 deg
  std::string note;             // where and why they diverge (saturation, amplitude, ...)
};

struct AnalysisResult {
  std::string controller;
  std::string scenario;
  double T_c_s = 0.0;
  bool estimates_live = true;
  OperatingPoint op;
  LinearLoop loop;
  std::vector<Pole> poles;
  bool stable = false;          // every |z| < 1 (neutral poles, |z| = 1 to 1e-9, listed apart)
  int neutral = 0;              // poles on the unit circle (a frozen-in estimate, an integrator)
  std::vector<AxisLoop> axes;
  double mimo_min_singular = 0.0, mimo_min_singular_w_radps = 0.0;  // min over w of sigma(I + L)
  std::vector<SimulatedPoint> simulated;
  std::vector<std::string> warnings;  // right-half-plane poles, margins below 6 dB / 30 deg
};

AnalysisResult analyze(const AnalysisSpec& spec);

// The margins a tuner can constrain (issue 14: `analysis.phase_margin_deg >= 30`), of a config
// at level trim at rest, the worst axis that has loop gain: phase_margin_deg, gain_margin_db,
// delay_margin_s, disk_alpha, disk_phase_margin_deg, and stable (1 or 0). An infinite margin
// reads as kInfiniteMargin; an unstable loop gives every margin 0.
inline const std::vector<std::string> kMarginMetrics = {
    "analysis.phase_margin_deg", "analysis.gain_margin_db", "analysis.delay_margin_s",
    "analysis.disk_alpha", "analysis.disk_phase_margin_deg", "analysis.stable"};
inline constexpr double kInfiniteMargin = 1e3;
double margin_metric(const AnalysisResult& r, const std::string& name);

io::Json to_json(const AnalysisResult& r);
// The terminal table: operating point, poles, margins, the simulated check.
std::string table_text(const AnalysisResult& r);

}  // namespace auvtune::studies::analysis
