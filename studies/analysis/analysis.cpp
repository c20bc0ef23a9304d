#include "analysis.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace auvtune::studies::analysis {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
const char* const kAxes[3] = {"roll", "pitch", "yaw"};
// The margins a tuned loop is expected to keep (the warning thresholds).
constexpr double kMinGainMargin_db = 6.0, kMinPhaseMargin_deg = 30.0;
// Agreement of the engine's response with the linear one (the figure).
constexpr double kAgree_db = 1.0, kAgree_deg = 5.0;
constexpr double kNeutral = 1e-9;  // |z| within this of 1: a pole on the unit circle

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

double db(std::complex<double> L) { return 20.0 * std::log10(std::abs(L)); }

// The phase of `L` brought within 180 deg of `near` (both in degrees).
double phase_near(std::complex<double> L, double near_deg) {
  double p = std::arg(L) * kDeg;
  return p + 360.0 * std::round((near_deg - p) / 360.0);
}

}  // namespace

void check_spec(const AnalysisSpec& s) {
  if (s.op.at_s && s.op.attitude_deg)
    throw ConfigError("--at", "--at and --attitude-deg name two operating points; give one");
  if (s.op.at_s && s.op.state)
    throw ConfigError("--at", "--at and a given state name two operating points; give one");
  if (s.op.at_s && s.op.speed_mps != 0.0)
    throw ConfigError("--speed", "--speed belongs to a trim (--attitude-deg); a run's speed is its own");
  if (s.op.attitude_deg) {
    const Vec3& a = *s.op.attitude_deg;
    if (!a.allFinite() || std::abs(a.x()) > 180.0 || std::abs(a.y()) >= 90.0 || std::abs(a.z()) > 180.0)
      throw ConfigError("--attitude-deg", "--attitude-deg must be finite with roll and yaw in [-180, 180] and "
                                          "pitch in (-90, 90) deg");
  }
  if (!std::isfinite(s.op.speed_mps) || std::abs(s.op.speed_mps) > 5.0)
    throw ConfigError("--speed", "--speed " + fmt("%g", s.op.speed_mps) + " is out of range; valid: [-5, 5] m/s");
  const double nyquist_hz = 0.5 / s.config.control_period_s();
  for (double f : s.sim_frequencies_hz)
    if (!(std::isfinite(f) && f > 0.0 && f < nyquist_hz))
      throw ConfigError("--fr-hz", "--fr-hz " + fmt("%g", f) + " is out of range; valid: (0, " +
                                       fmt("%g", nyquist_hz) + ") Hz, below the Nyquist frequency of the control rate");
  if (!(std::isfinite(s.sim_amplitude_Nm) && s.sim_amplitude_Nm > 0.0 &&
        s.sim_amplitude_Nm <= s.config.controllers.torque_limit_Nm))
    throw ConfigError("--fr-amplitude", "--fr-amplitude " + fmt("%g", s.sim_amplitude_Nm) +
                                            " is out of range; valid: (0, " +
                                            fmt("%g", s.config.controllers.torque_limit_Nm) + "] N m");
  if (s.bode_points < 20 || s.bode_points > 5000)
    throw ConfigError("bode_points", "bode_points must be in [20, 5000]");
}

AnalysisResult analyze(const AnalysisSpec& spec) {
  check_spec(spec);
  AnalysisResult r;
  r.controller = to_string(spec.config.controller);
  r.scenario = spec.config.scenario.name;
  r.estimates_live = spec.op.estimates_live;
  std::vector<std::string> notes;
  const Config cfg = analysis_config(spec.config, spec.op, notes);
  r.T_c_s = cfg.control_period_s();
  Simulation sim(cfg);
  r.op = operating_point(spec.config, spec.op, sim, notes);
  const LoopCoordinates coords = coordinates_at(r.op, cfg, spec.op.estimates_live);
  const LoopMap map(sim, coords);
  r.loop = linearize(map, r.T_c_s);
  r.poles = closed_loop_poles(r.loop);

  r.stable = true;
  for (const Pole& p : r.poles) {
    const double m = std::abs(p.z);
    if (std::abs(m - 1.0) <= kNeutral) ++r.neutral;
    else if (m > 1.0) {
      r.stable = false;
      r.warnings.push_back("unstable pole at s = " + fmt("%.4g", p.s->real()) +
                           (p.pair ? " +- j" + fmt("%.4g", p.s->imag()) : std::string()) + " 1/s (" + p.dominant + ")");
    }
  }

  // Clipping at the operating point: the clipped axes have no loop gain in the linearisation.
  map.advance(Eigen::VectorXd::Zero(coords.size()), Vec3::Zero());
  const Vec3 y = r.loop.command_B_Nm;
  const double limit = std::min(cfg.controllers.torque_limit_Nm,
                                cfg.plant.thrusters() ? cfg.controllers.torque_limit_Nm : cfg.plant.actuators.torque_limit_Nm);
  const bool thrusters_clipped = sim.thrusters() && sim.thrusters()->at_limit_mask() != 0;
  if (thrusters_clipped) r.warnings.push_back("some thruster is at its limit at the operating point");

  const double w_nyquist = std::numbers::pi / r.T_c_s;
  const std::vector<double> grid = log_grid(spec.w_min_radps, 0.999 * w_nyquist, spec.bode_points);
  for (int i = 0; i < 3; ++i) {
    AxisLoop a;
    a.axis = kAxes[i];
    a.saturated = std::abs(y[i]) >= limit;
    if (a.saturated) r.warnings.push_back(a.axis + ": the torque command is clipped at the operating point (its loop gain is 0 here)");
    const LoopResponse L = axis_loop(r.loop, i);
    std::vector<std::complex<double>> v;
    v.reserve(grid.size());
    for (double w : grid) v.push_back(L(w));
    a.w_radps = grid;
    a.phase_deg = unwrapped_phase_deg(v);
    for (const auto& l : v) a.magnitude_db.push_back(db(l));
    // No loop gain (a clipped command, or a layout without torque about the axis, PLANT.md 6):
    // margins would read as a loop that tolerates anything, so none are given.
    double peak = 0.0;
    for (const auto& l : v) peak = std::max(peak, std::abs(l));
    a.no_authority = !a.saturated && peak < 1e-9;
    if (a.no_authority)
      r.warnings.push_back(a.axis + ": the actuators produce no torque about this axis (its loop gain is 0; its poles are the plant's own)");
    if (!a.open()) a.margins = margins_of(L, grid);
    if (a.margins.gain_margin_db && *a.margins.gain_margin_db < kMinGainMargin_db)
      r.warnings.push_back(a.axis + ": gain margin " + fmt("%.2f", *a.margins.gain_margin_db) + " dB is below 6 dB");
    if (a.margins.phase_margin_deg && *a.margins.phase_margin_deg < kMinPhaseMargin_deg)
      r.warnings.push_back(a.axis + ": phase margin " + fmt("%.1f", *a.margins.phase_margin_deg) + " deg is below 30 deg");
    r.axes.push_back(std::move(a));
  }
  r.mimo_min_singular = std::numeric_limits<double>::infinity();
  for (double w : grid) {
    const Eigen::Matrix3cd M = Eigen::Matrix3cd::Identity() + mimo_loop(r.loop, w);
    const double s = Eigen::JacobiSVD<Eigen::Matrix3cd>(M).singularValues().minCoeff();
    if (s < r.mimo_min_singular) {
      r.mimo_min_singular = s;
      r.mimo_min_singular_w_radps = w;
    }
  }

  if (spec.simulate) {
    // Settle for three time constants of the slowest decaying pole (2 to 30 s).
    double tau_slow = 0.0;
    for (const Pole& p : r.poles)
      if (p.tau_s && std::abs(std::abs(p.z) - 1.0) > kNeutral) tau_slow = std::max(tau_slow, *p.tau_s);
    const double settle_s = std::clamp(3.0 * tau_slow, 2.0, 30.0);
    for (int i = 0; i < 3; ++i) {
      if (r.axes[i].open()) continue;  // nothing to measure without loop gain
      std::vector<double> f_hz = spec.sim_frequencies_hz;
      if (f_hz.empty()) {
        const auto& wc = r.axes[i].margins.crossover_w_radps;
        const double hi = 0.1 * w_nyquist;
        const double lo = wc ? std::min(*wc / 4.0, hi / 16.0) : 0.5;
        for (double w : log_grid(lo, wc ? std::min(4.0 * *wc, hi) : 60.0, 5)) f_hz.push_back(w / (2.0 * std::numbers::pi));
      }
      const LoopResponse L = axis_loop(r.loop, i);
      for (double f : f_hz) {
        InjectionSpec is;
        is.axis = i;
        is.frequency_hz = f;
        is.amplitude_Nm = spec.sim_amplitude_Nm;
        is.settle_s = settle_s;
        const InjectionResult m = inject(sim, r.op.state, is);
        SimulatedPoint p;
        p.axis = kAxes[i];
        p.frequency_hz = m.frequency_hz;
        const std::complex<double> lin = L(2.0 * std::numbers::pi * m.frequency_hz);
        p.linear_magnitude_db = db(lin);
        p.linear_phase_deg = phase_near(lin, -180.0);
        if (!m.fault.empty()) {
          p.note = "the run diverged: " + m.fault;
        } else {
          p.magnitude_db = db(m.L);
          p.phase_deg = phase_near(m.L, p.linear_phase_deg);
          p.agrees = std::abs(p.magnitude_db - p.linear_magnitude_db) <= kAgree_db &&
                     std::abs(p.phase_deg - p.linear_phase_deg) <= kAgree_deg;
          if (m.saturated) p.note = "the sine clips the actuators (saturation): a smaller --fr-amplitude";
          else if (!p.agrees && !r.op.equilibrium) p.note = "the operating point moves: the loop is not time-invariant here";
          else if (!p.agrees) p.note = "nonlinear at this amplitude or frequency: try a smaller --fr-amplitude";
        }
        r.simulated.push_back(p);
      }
    }
  }
  return r;
}

double margin_metric(const AnalysisResult& r, const std::string& name) {
  if (name == "analysis.stable") return r.stable ? 1.0 : 0.0;
  if (!r.stable) return 0.0;
  double worst = kInfiniteMargin;
  for (const AxisLoop& a : r.axes) {
    if (a.open()) continue;
    const Margins& m = a.margins;
    std::optional<double> v;
    if (name == "analysis.phase_margin_deg") v = m.phase_margin_deg;
    else if (name == "analysis.gain_margin_db") v = m.gain_margin_db;
    else if (name == "analysis.delay_margin_s") v = m.delay_margin_s;
    else if (name == "analysis.disk_alpha") v = m.disk_alpha;
    else if (name == "analysis.disk_phase_margin_deg") v = m.disk_phase_margin_deg;
    else throw std::invalid_argument(name + " is not a margin metric");
    if (v) worst = std::min(worst, *v);
  }
  return worst;
}

namespace {

io::Json opt(const std::optional<double>& x) { return x ? io::Json(*x) : io::Json(nullptr); }

io::Json vec(const Vec3& v) { return io::Json::array({v.x(), v.y(), v.z()}); }

}  // namespace

io::Json to_json(const AnalysisResult& r) {
  io::Json j;
  j["controller"] = r.controller;
  j["scenario"] = r.scenario;
  j["control_period_s"] = r.T_c_s;
  j["estimates"] = r.estimates_live ? "live" : "frozen";
  io::Json op;
  op["kind"] = r.op.kind;
  op["t_s"] = r.op.t_s;
  op["attitude_deg"] = vec(r.op.attitude_deg);
  op["setpoint_deg"] = vec(r.op.setpoint_deg);
  op["speed_mps"] = r.op.speed_mps;
  op["rates_radps"] = vec(r.op.state.x.w_B_radps);
  op["velocity_B_mps"] = vec(r.op.state.x.v_B_mps);
  op["controller_states"] = std::vector<double>(r.op.state.controller.data(),
                                                r.op.state.controller.data() + r.op.state.controller.size());
  op["command_B_Nm"] = vec(r.loop.command_B_Nm);
  op["residual"] = r.op.residual;
  op["equilibrium"] = r.op.equilibrium;
  op["notes"] = r.op.notes;
  j["operating_point"] = op;
  io::Json states = io::Json::array();
  for (const StateLabel& s : r.loop.labels) states.push_back({{"name", s.name}, {"group", s.group}, {"unit", s.unit}});
  j["states"] = states;
  io::Json poles = io::Json::array();
  for (const Pole& p : r.poles) {
    io::Json q;
    q["z"] = {p.z.real(), p.z.imag()};
    q["s"] = p.s ? io::Json::array({p.s->real(), p.s->imag()}) : io::Json(nullptr);
    q["wn_radps"] = p.wn_radps;
    q["zeta"] = p.zeta;
    q["tau_s"] = opt(p.tau_s);
    q["pair"] = p.pair;
    q["dominant"] = p.dominant;
    q["group"] = p.group;
    q["participation"] = p.participation;
    poles.push_back(q);
  }
  j["poles"] = poles;
  j["stable"] = r.stable;
  j["neutral_poles"] = r.neutral;
  io::Json axes = io::Json::array();
  for (const AxisLoop& a : r.axes) {
    const Margins& m = a.margins;
    axes.push_back({{"axis", a.axis},
                    {"saturated", a.saturated},
                    {"no_authority", a.no_authority},
                    {"gain_margin_db", opt(m.gain_margin_db)},
                    {"gain_margin_w_radps", opt(m.gain_margin_w_radps)},
                    {"gain_margin_low_db", opt(m.gain_margin_low_db)},
                    {"gain_margin_low_w_radps", opt(m.gain_margin_low_w_radps)},
                    {"phase_margin_deg", opt(m.phase_margin_deg)},
                    {"crossover_w_radps", opt(m.crossover_w_radps)},
                    {"delay_margin_s", opt(m.delay_margin_s)},
                    {"disk_alpha", a.open() ? io::Json(nullptr) : io::Json(m.disk_alpha)},
                    {"disk_w_radps", a.open() ? io::Json(nullptr) : io::Json(m.disk_w_radps)},
                    {"disk_gain_margin_db", opt(m.disk_gain_margin_db)},
                    {"disk_phase_margin_deg", a.open() ? io::Json(nullptr) : io::Json(m.disk_phase_margin_deg)},
                    {"bode", {{"w_radps", a.w_radps}, {"magnitude_db", a.magnitude_db}, {"phase_deg", a.phase_deg}}}});
  }
  j["loops"] = axes;
  j["mimo"] = {{"min_singular_value", r.mimo_min_singular}, {"at_w_radps", r.mimo_min_singular_w_radps}};
  io::Json sim = io::Json::array();
  for (const SimulatedPoint& p : r.simulated)
    sim.push_back({{"axis", p.axis},
                   {"frequency_hz", p.frequency_hz},
                   {"magnitude_db", p.magnitude_db},
                   {"phase_deg", p.phase_deg},
                   {"linear_magnitude_db", p.linear_magnitude_db},
                   {"linear_phase_deg", p.linear_phase_deg},
                   {"agrees", p.agrees},
                   {"note", p.note}});
  j["simulated"] = sim;
  j["warnings"] = r.warnings;
  return j;
}

std::string table_text(const AnalysisResult& r) {
  std::string o;
  char b[512];
  const OperatingPoint& op = r.op;
  std::snprintf(b, sizeof b, "# analyze: %s on %s, T_c = %g ms%s\n\n", r.controller.c_str(), r.scenario.c_str(),
                r.T_c_s * 1e3,
                r.controller == "adaptive" ? (r.estimates_live ? ", Theta-hat live" : ", Theta-hat frozen") : "");
  o += b;
  std::snprintf(b, sizeof b,
                "operating point (%s%s): attitude (%.3f, %.3f, %.3f) deg, setpoint (%.3f, %.3f, %.3f) deg, "
                "surge %.3g m/s; %s (max |dz| per period %.2g)\n",
                op.kind.c_str(), op.kind == "run" ? (", t = " + fmt("%g", op.t_s) + " s").c_str() : "",
                op.attitude_deg.x(), op.attitude_deg.y(), op.attitude_deg.z(), op.setpoint_deg.x(),
                op.setpoint_deg.y(), op.setpoint_deg.z(), op.speed_mps,
                op.equilibrium ? "an equilibrium" : "NOT an equilibrium", op.residual);
  o += b;
  for (const std::string& n : op.notes) o += "  note: " + n + "\n";
  o += "\nclosed-loop poles, slowest first (s = ln z / T_c):\n";
  o += "  s (1/s)                      wn (rad/s)   zeta     tau (s)    dominant state (group)\n";
  for (const Pole& p : r.poles) {
    const bool neutral = std::abs(std::abs(p.z) - 1.0) <= kNeutral;
    std::string s = !p.s     ? std::string("z = 0 (no memory)")
                    : neutral ? std::string("0 (neutral, |z| = 1)")
                              : fmt("%.4f", p.s->real()) + (p.pair ? " +- j" + fmt("%.4f", p.s->imag()) : "");
    std::snprintf(b, sizeof b, "  %-28s %-12.4g %-8.4f %-10s %s (%s, %.0f %%)\n", s.c_str(), p.wn_radps, p.zeta,
                  p.tau_s ? fmt("%.4g", *p.tau_s).c_str() : "-", p.dominant.c_str(), p.group.c_str(),
                  100.0 * p.participation);
    o += b;
  }
  std::snprintf(b, sizeof b, "  %s; %d on the unit circle\n", r.stable ? "stable" : "UNSTABLE", r.neutral);
  o += b;
  o += "\nloop broken at the actuators, one axis at a time (the others closed):\n";
  o += "  axis   GM (dB) at rad/s      PM (deg) at rad/s     delay margin (ms)  disk alpha  disk GM (dB)  disk PM (deg)\n";
  const auto at = [](const std::optional<double>& v, const std::optional<double>& w, const char* f) {
    return v ? fmt(f, *v) + " @ " + fmt("%.4g", *w) : std::string("inf");
  };
  for (const AxisLoop& a : r.axes) {
    const Margins& m = a.margins;
    if (a.open()) {
      o += "  " + a.axis + std::string(7 - a.axis.size(), ' ') +
           (a.saturated ? "clipped at the operating point" : "no actuator authority about this axis") +
           ": no loop gain, no margins\n";
      continue;
    }
    std::snprintf(b, sizeof b, "  %-6s %-21s %-21s %-18s %-11.4f %-13s %.2f%s\n", a.axis.c_str(),
                  at(m.gain_margin_db, m.gain_margin_w_radps, "%.2f").c_str(),
                  at(m.phase_margin_deg, m.crossover_w_radps, "%.2f").c_str(),
                  m.delay_margin_s ? fmt("%.2f", *m.delay_margin_s * 1e3).c_str() : "inf", m.disk_alpha,
                  m.disk_gain_margin_db ? fmt("%.2f", *m.disk_gain_margin_db).c_str() : "inf", m.disk_phase_margin_deg, "");
    o += b;
  }
  std::snprintf(b, sizeof b, "  MIMO: min over w of sigma_min(I + L) = %.4f at %.4g rad/s\n", r.mimo_min_singular,
                r.mimo_min_singular_w_radps);
  o += b;
  if (!r.simulated.empty()) {
    o += "\nfrequency response measured on the engine (a sine at the actuators) against the linearisation:\n";
    o += "  axis   f (Hz)     engine dB / deg        linear dB / deg        agrees\n";
    for (const SimulatedPoint& p : r.simulated) {
      std::snprintf(b, sizeof b, "  %-6s %-10.4g %8.3f / %-12.2f %8.3f / %-12.2f %s%s\n", p.axis.c_str(),
                    p.frequency_hz, p.magnitude_db, p.phase_deg, p.linear_magnitude_db, p.linear_phase_deg,
                    p.agrees ? "yes" : "NO", p.note.empty() ? "" : ("  " + p.note).c_str());
      o += b;
    }
  }
  if (!r.warnings.empty()) {
    o += "\nwarnings:\n";
    for (const std::string& w : r.warnings) o += "  " + w + "\n";
  }
  return o;
}

}  // namespace auvtune::studies::analysis
