#include "config_json.hpp"
#include "io/config_detail.hpp"
#include "json_text.hpp"
#include "plant.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

namespace auvtune::io {
namespace {
using namespace detail;

// ---------------------------------------------------------------------------------------------
// Ranges and messages

struct Range {
  double lo, hi;
  bool lo_open, hi_open;
  bool contains(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
};
constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Range above(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]

}  // namespace
namespace detail {
std::string fmt_num(double x) {
  std::ostringstream s;
  s.precision(12);
  s << x;
  return s.str();
}
}  // namespace detail
namespace {

std::string describe(const Range& r, const std::string& unit) {
  std::string s = (r.lo_open ? "(" : "[") + fmt_num(r.lo) + ", " + fmt_num(r.hi) +
                  (r.hi_open ? ")" : "]");
  if (!unit.empty()) s += " " + unit;
  return s;
}

}  // namespace
namespace detail {
std::string show(const Json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}
}  // namespace detail
namespace {

}  // namespace
namespace detail {
[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw ConfigError(field, "config error: " + field + " " + what);
}
}  // namespace detail
namespace {

}  // namespace
namespace detail {
std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}
}  // namespace detail
namespace {

size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1] ? 1u : 0u)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace
namespace detail {
[[noreturn]] void fail_unknown_key(const std::string& path, const std::string& key,
                                   const std::vector<std::string>& known,
                                   const std::string& origin) {
  std::string best;
  size_t best_d = std::numeric_limits<size_t>::max();
  for (const auto& k : known) {
    const size_t d = edit_distance(key, k);
    if (d < best_d) best_d = d, best = k;
  }
  std::string msg = "config error: unknown key " + join(path, key);
  if (!origin.empty()) msg += " in " + origin;
  if (!best.empty() && best_d <= std::max<size_t>(2, key.size() / 3)) {
    msg += " (did you mean " + join(path, best) + "?)";
  } else if (!known.empty()) {
    msg += "; valid keys:";
    for (const auto& k : known) msg += " " + k;
  }
  throw ConfigError(join(path, key), msg);
}
}  // namespace detail
namespace {

// A string that spells a non-finite number ("nan", "-inf", "Infinity"): JSON cannot carry
// those, so --set and hand-written files that try get a message about finiteness, not type.
bool spells_non_finite(const std::string& s) {
  // A numeral beyond double's range ("1e400") is infinite too.
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (!s.empty() && end == s.c_str() + s.size() && !std::isfinite(x)) return true;
  std::string t;
  for (char c : s) t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t = t.substr(1);
  return t == "nan" || t == "inf" || t == "infinity";
}

double read_number(const Json& v, const std::string& field, const Range& r,
                   const std::string& unit) {
  const std::string valid = "; valid: " + describe(r, unit);
  if (v.is_string() && spells_non_finite(v.get<std::string>())) {
    fail(field, "= " + v.get<std::string>() + " is not a finite number" + valid);
  }
  if (!v.is_number()) fail(field, "= " + show(v) + " is not a number" + valid);
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(field, "= " + show(v) + " is not a finite number" + valid);
  if (!r.contains(x)) fail(field, "= " + fmt_num(x) + " is out of range" + valid);
  return x;
}

// ---------------------------------------------------------------------------------------------
// Schema visitors

template <class E>
using Options = std::initializer_list<std::pair<const char*, E>>;

class Writer {
 public:
  explicit Writer(Json& out) : out_(out) { out_ = Json::object(); }
  void num(const char* key, double& x, Range, const char*) { out_[key] = x; }
  template <int N>
  void vec(const char* key, Eigen::Matrix<double, N, 1>& x, Range, const char*) {
    Json a = Json::array();
    for (int i = 0; i < N; ++i) a.push_back(x[i]);
    out_[key] = a;
  }
  void flag(const char* key, bool& b) { out_[key] = b; }
  void text(const char* key, std::string& s) { out_[key] = s; }
  template <class E>
  void choice(const char* key, E& e, Options<E> opts) {
    for (const auto& [name, value] : opts)
      if (value == e) out_[key] = name;
  }
  template <class I>
  void whole(const char* key, I& x, double, double) { out_[key] = x; }
  template <class T>
  void object(const char* key, T& sub);
  template <class T>
  void list(const char* key, std::vector<T>& items, size_t, size_t, const char*, const char*);
  // A value computed from the others (a report): written, and ignored when read back.
  template <class F>
  void derived(const char* key, F&& make) { out_[key] = make(); }

 private:
  Json& out_;
};

class Reader {
 public:
  Reader(const Json& in, std::string path) : in_(in), path_(std::move(path)) {
    if (!in_.is_object()) {
      fail(path_.empty() ? "(root)" : path_, "= " + show(in_) + " is not an object");
    }
  }
  void num(const char* key, double& x, Range r, const char* unit) {
    if (const Json* v = take(key)) x = read_number(*v, join(path_, key), r, unit);
  }
  template <int N>
  void vec(const char* key, Eigen::Matrix<double, N, 1>& x, Range r, const char* unit) {
    const Json* v = take(key);
    if (!v) return;
    const std::string field = join(path_, key);
    if (!v->is_array() || v->size() != N) {
      fail(field, "= " + show(*v) + " is not an array of " + std::to_string(N) +
                      " numbers; valid: each in " + describe(r, unit));
    }
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i)
      out[i] = read_number((*v)[i], field + "[" + std::to_string(i) + "]", r, unit);
    x = out;
  }
  void flag(const char* key, bool& b) {
    const Json* v = take(key);
    if (!v) return;
    if (!v->is_boolean()) fail(join(path_, key), "= " + show(*v) + " is not a boolean; valid: true, false");
    b = v->get<bool>();
  }
  void text(const char* key, std::string& s) {
    const Json* v = take(key);
    if (!v) return;
    if (!v->is_string() || v->get<std::string>().empty() || v->get<std::string>().size() > 200)
      fail(join(path_, key), "= " + show(*v) + " is not a string; valid: 1 to 200 characters");
    s = v->get<std::string>();
  }
  template <class E>
  void choice(const char* key, E& e, Options<E> opts) {
    const Json* v = take(key);
    if (!v) return;
    std::string valid;
    for (const auto& [name, value] : opts) {
      valid += (valid.empty() ? "" : ", ") + std::string(name);
      if (v->is_string() && v->get<std::string>() == name) {
        e = value;
        return;
      }
    }
    fail(join(path_, key), "= " + show(*v) + " is not one of the choices; valid: " + valid);
  }
  // A whole number in [lo, hi] (seeds, counts, an axis index); 3.0 reads as 3, 3.5 does not.
  template <class I>
  void whole(const char* key, I& x, double lo, double hi) {
    const Json* v = take(key);
    if (!v) return;
    const std::string field = join(path_, key);
    const std::string valid = "; valid: a whole number in [" + fmt_num(lo) + ", " + fmt_num(hi) + "]";
    const double d = read_number(*v, field, closed(lo, hi), "");
    if (d != std::floor(d)) fail(field, "= " + show(*v) + " is not a whole number" + valid);
    // Above 2^53 a double no longer holds every whole number: read those from the integer.
    if (v->is_number_unsigned()) x = static_cast<I>(v->get<uint64_t>());
    else if (v->is_number_integer()) x = static_cast<I>(v->get<int64_t>());
    else x = static_cast<I>(d);
  }
  template <class T>
  void object(const char* key, T& sub);
  template <class T>
  void list(const char* key, std::vector<T>& items, size_t min, size_t max, const char* noun,
            const char* shape);
  // A derived value may come back as written (a resolved config read again), never changed.
  template <class F>
  void derived(const char* key, F&& make) {
    const Json* v = take(key);
    if (v && *v != make()) {
      fail(join(path_, key), "= " + show(*v) + " is computed from the other fields, not set; valid: "
                             "leave it out (it is " + show(make()) + " here)");
    }
  }

  // Rejects every key the schema did not visit, suggesting the nearest valid one.
  void finish(const std::string& origin = "") const {
    for (auto it = in_.begin(); it != in_.end(); ++it) {
      if (std::find(known_.begin(), known_.end(), it.key()) == known_.end())
        fail_unknown_key(path_, it.key(), known_, origin);
    }
  }

 private:
  const Json* take(const char* key) {
    known_.push_back(key);
    auto it = in_.find(key);
    return it == in_.end() ? nullptr : &*it;
  }
  const Json& in_;
  std::string path_;
  std::vector<std::string> known_;
};

template <class V>
void visit(V& v, VehicleConfig& c) {
  v.num("mass", c.mass_kg, above(0, 1e4), "kg");
  v.vec("size", c.size_m, above(0, 100), "m");
  v.vec("inertia", c.inertia_kgm2, above(0, 1e4), "kg m^2");
  v.vec("damping_quadratic", c.damping_quadratic_Nms2, closed(0, 1e4), "N m s^2");
  v.vec("damping_linear", c.damping_linear_Nms, closed(0, 1e4), "N m s");
  v.vec("drag_linear", c.drag_linear_Nspm, closed(0, 1e6), "N s/m");
  v.vec("drag_quadratic", c.drag_quadratic_Ns2pm2, closed(0, 1e6), "N s^2/m^2");
  v.num("surge_gain", c.surge_gain_Nspm, closed(0, 1e6), "N s/m");
}

// "vehicle": the value follows the config's vehicle (MODEL.md); "explicit": the config sets it.
template <class V>
void visit_source(V& v, const char* key, ValueSource& s) {
  v.choice(key, s,
           Options<ValueSource>{{"vehicle", ValueSource::kVehicle},
                                {"explicit", ValueSource::kExplicit}});
}

// A gain set alone is the object the gains API reads and writes; inside a Config it also says
// where the values that default to the vehicle's come from (in_config).
template <class V>
void visit(V& v, PidGains& g, bool in_config = false) {
  v.vec("kp", g.kp, closed(0, 1e5), "1/s^2");
  v.vec("kd", g.kd, closed(0, 1e5), "1/s");
  v.vec("ki", g.ki, closed(0, 1e5), "1/s^3");
  v.choice("error_frame", g.error_frame,
           Options<ErrorFrame>{{"body", ErrorFrame::kBody}, {"ned", ErrorFrame::kNed}});
  v.vec("inertia_estimate", g.inertia_estimate_kgm2, above(0, 1e4), "kg m^2");
  if (in_config) visit_source(v, "inertia_estimate_from", g.inertia_estimate_from);
  v.flag("restoring_feedforward", g.restoring_feedforward);
  v.vec("r_B_estimate_m", g.r_B_estimate_m, closed(-10, 10), "m");
  v.num("buoyancy_estimate_N", g.buoyancy_estimate_N, closed(0, 1e7), "N");
  if (in_config) visit_source(v, "buoyancy_estimate_from", g.buoyancy_estimate_from);
}

template <class V>
void visit(V& v, AdaptiveGains& g, bool in_config = false) {
  v.vec("kd", g.kd, closed(0, 1e5), "N m s");
  v.vec("lambda", g.lambda, closed(0, 1e4), "1/s");
  v.vec("gamma", g.gamma, closed(0, 1e6), "");
  v.vec("theta0", g.theta0, closed(0, 1e4), "(kg m^2, N m s^2)");
  v.vec("theta_max", g.theta_max, above(0, 1e4), "(kg m^2, N m s^2)");
  if (in_config) visit_source(v, "theta_max_from", g.theta_max_from);
  v.choice("regressor", g.regressor,
           Options<Regressor>{{"reference", Regressor::kReference},
                              {"desired", Regressor::kDesired}});
  v.flag("restoring_term", g.restoring_term);
  v.num("restoring_gamma", g.restoring_gamma, closed(0, 1e6), "");
  v.num("restoring_theta0", g.restoring_theta0, closed(0, 1e6), "N m");
  v.num("restoring_theta_max", g.restoring_theta_max, above(0, 1e6), "N m");
}

struct PidInConfig {
  PidGains& g;
};
struct AdaptiveInConfig {
  AdaptiveGains& g;
};
template <class V>
void visit(V& v, PidInConfig& p) {
  visit(v, p.g, true);
}
template <class V>
void visit(V& v, AdaptiveInConfig& a) {
  visit(v, a.g, true);
}

template <class V>
void visit(V& v, ControllersConfig& c) {
  v.num("rate_hz", c.rate_hz, closed(1, 1e5), "Hz");
  v.num("torque_limit", c.torque_limit_Nm, above(0, 1e4), "N m");
  PidInConfig pid{c.pid};
  AdaptiveInConfig adaptive{c.adaptive};
  v.object("pid", pid);
  v.object("adaptive", adaptive);
}

template <class V>
void visit(V& v, ContactConfig& c) {
  v.num("stiffness", c.stiffness_Npm, above(0, 1e9), "N/m");
  v.num("damping", c.damping_Nspm, closed(0, 1e7), "N s/m");
  v.num("friction", c.friction, closed(0, 10), "");
  v.num("friction_speed", c.friction_speed_mps, above(0, 10), "m/s");
  v.num("margin", c.margin_m, closed(0, 1), "m");
}

template <class V>
void visit(V& v, TankConfig& c) {
  v.vec("size", c.size_m, above(0, 1e5), "m");
  v.vec("center", c.center_m, closed(-1e5, 1e5), "m");
  v.num("wall_thickness", c.wall_thickness_m, above(0, 1e3), "m");
  v.object("contact", c.contact);
}

template <class V>
void visit(V& v, PhysicsConfig& c) {
  v.num("dt", c.dt_s, closed(1e-6, 0.01), "s");
  v.flag("contacts", c.contacts);
  v.num("max_rate", c.max_rate_radps, above(0, 1e6), "rad/s");
  v.num("max_speed", c.max_speed_mps, above(0, 1e6), "m/s");
}

template <class V>
void visit(V& v, InitialState& c) {
  v.vec("position", c.position_m, closed(-1e5, 1e5), "m");
  v.vec("euler_deg", c.euler_deg, closed(-180, 180), "deg");
  v.vec("velocity", c.velocity_mps, closed(-100, 100), "m/s");
  v.vec("rates", c.rates_radps, closed(-100, 100), "rad/s");
}

template <class V>
void visit(V& v, ScheduleRow& r) {
  v.num("t", r.t_s, closed(0, 1e6), "s");
  v.num("u", r.u_mps, closed(-10, 10), "m/s");
  v.num("phi_deg", r.phi_deg, closed(-180, 180), "deg");
  v.num("theta_deg", r.theta_deg, closed(-90, 90), "deg");
  v.num("psi_deg", r.psi_deg, closed(-180, 180), "deg");
}

template <class V>
void visit(V& v, SmoothingConfig& c) {
  v.flag("enabled", c.enabled);
  v.num("duration", c.duration_s, above(0, 1e3), "s");
}

constexpr size_t kMaxScheduleRows = 100000;
constexpr const char* kScheduleRowShape = "{t, u, phi_deg, theta_deg, psi_deg}";

template <class V>
void schedule_rows(V& v, std::vector<ScheduleRow>& rows, const char* key = "schedule") {
  v.list(key, rows, 1, kMaxScheduleRows, "rows", kScheduleRowShape);
}

template <class V>
void visit(V& v, ScenarioConfig& c) {
  v.text("name", c.name);
  v.num("duration", c.duration_s, above(0, 1e5), "s");
  v.object("initial", c.initial);
  schedule_rows(v, c.schedule);
  v.object("smoothing", c.smoothing);
  v.choice("end", c.end,
           Options<ScenarioEnd>{{"hold", ScenarioEnd::kHold}, {"pause", ScenarioEnd::kPause}, {"loop", ScenarioEnd::kLoop}});
}


}  // namespace

Json allocation_json(const std::vector<Thruster>& thrusters) {
  const AllocationReport r = allocation_report(thrusters);
  Json j = {{"thrusters", r.thrusters}, {"rank", r.rank}};
  Json dirs = Json::array();
  for (const Wrench6& u : r.unreachable) {
    Json d = Json::array();
    for (int i = 0; i < 6; ++i) d.push_back(u[i]);
    dirs.push_back(d);
  }
  // Wrench directions [X, Y, Z, K, M, N] (N, N m) that no thrust produces: those the pseudo-inverse
  // gives nothing (PLANT.md 6).
  j["unreachable"] = dirs;
  return j;
}

namespace {

// ---------------------------------------------------------------------------------------------
// The plant of PLANT.md. Its keys carry their units (buoyancy_N, r_B_m, ...), as the issue that
// asked for it named them.

constexpr uint64_t kMaxSeed = 9007199254740992ull;  // 2^53: every whole number below is a double

struct CurrentGaussMarkov {
  GaussMarkovConfig& g;
};
struct TorqueGaussMarkov {
  GaussMarkovConfig& g;
};
template <class V>
void visit(V& v, CurrentGaussMarkov& c) {
  v.num("sigma_mps", c.g.sigma, closed(0, 10), "m/s");
  v.num("tau_s", c.g.tau_s, above(0, 1e6), "s");
  v.whole("seed", c.g.seed, 0, static_cast<double>(kMaxSeed));
}
template <class V>
void visit(V& v, TorqueGaussMarkov& c) {
  v.num("sigma_Nm", c.g.sigma, closed(0, 1e4), "N m");
  v.num("tau_s", c.g.tau_s, above(0, 1e6), "s");
  v.whole("seed", c.g.seed, 0, static_cast<double>(kMaxSeed));
}

template <class V>
void visit(V& v, HydrostaticsConfig& c) {
  v.flag("enabled", c.enabled);
  v.num("buoyancy_N", c.buoyancy_N, closed(0, 1e7), "N");
  visit_source(v, "buoyancy_from", c.buoyancy_from);
  v.vec("r_B_m", c.r_B_m, closed(-10, 10), "m");
}

template <class V>
void visit(V& v, AddedMassConfig& c) {
  v.flag("enabled", c.enabled);
  v.vec("A1_kg", c.A1_kg, closed(0, 1e5), "kg");
  v.vec("A2_kgm2", c.A2_kgm2, closed(0, 1e5), "kg m^2");
}

template <class V>
void visit(V& v, CurrentConfig& c) {
  v.flag("enabled", c.enabled);
  v.vec("velocity_ned_mps", c.velocity_ned_mps, closed(-10, 10), "m/s");
  CurrentGaussMarkov gm{c.gauss_markov};
  v.object("gauss_markov", gm);
}

template <class V>
void visit(V& v, TorquePulse& p) {
  v.num("t_start", p.t_start_s, closed(0, 1e6), "s");
  v.num("t_end", p.t_end_s, closed(0, 1e6), "s");
  v.vec("torque_Nm", p.torque_Nm, closed(-1e4, 1e4), "N m");
}

template <class V>
void visit(V& v, TorqueWave& w) {
  v.whole("axis", w.axis, 0, 2);
  v.num("amplitude_Nm", w.amplitude_Nm, closed(0, 1e4), "N m");
  v.num("frequency_hz", w.frequency_hz, closed(0, 1e3), "Hz");
  v.num("phase_deg", w.phase_deg, closed(-360, 360), "deg");
}

template <class V>
void visit(V& v, DisturbanceConfig& c) {
  v.vec("bias_Nm", c.bias_Nm, closed(-1e4, 1e4), "N m");
  v.list("pulses", c.pulses, 0, 1000, "pulses", "{t_start, t_end, torque_Nm}");
  v.list("wave", c.wave, 0, 100, "waves", "{axis, amplitude_Nm, frequency_hz, phase_deg}");
  TorqueGaussMarkov gm{c.random};
  v.object("random", gm);
}

template <class V>
void visit(V& v, SensorsConfig& c) {
  v.flag("enabled", c.enabled);
  v.num("gyro_sigma_radps", c.gyro_sigma_radps, closed(0, 10), "rad/s");
  v.num("gyro_bias_walk_radps_sqrt_s", c.gyro_bias_walk_radps_sqrt_s, closed(0, 10),
        "rad/s/sqrt(s)");
  v.num("attitude_sigma_rad", c.attitude_sigma_rad, closed(0, 1), "rad");
  v.whole("delay_samples", c.delay_samples, 0, 10000);
  v.whole("seed", c.seed, 0, static_cast<double>(kMaxSeed));
}

template <class V>
void visit(V& v, Thruster& t) {
  v.vec("position_m", t.position_m, closed(-100, 100), "m");
  v.vec("direction", t.direction, closed(-1, 1), "(unit vector)");
  v.num("min_N", t.min_N, closed(-1e5, 1e5), "N");
  v.num("max_N", t.max_N, closed(-1e5, 1e5), "N");
  v.num("time_constant_s", t.time_constant_s, closed(0, 100), "s");
}

template <class V>
void visit(V& v, ActuatorsConfig& c) {
  v.choice("model", c.model,
           Options<ActuatorModel>{{"torque_box", ActuatorModel::kTorqueBox},
                                  {"thrusters", ActuatorModel::kThrusters}});
  v.num("torque_limit_Nm", c.torque_limit_Nm, above(0, 1e4), "N m");
  v.list("thrusters", c.thrusters, 1, static_cast<size_t>(kMaxThrusters), "thrusters",
         "{position_m, direction, min_N, max_N, time_constant_s}");
  // What the layout can reach: derived from the thrusters, written for the reader of the resolved
  // config, ignored when read back.
  v.derived("allocation", [&] { return allocation_json(c.thrusters); });
}

template <class V>
void visit(V& v, PlantConfig& c) {
  v.object("hydrostatics", c.hydrostatics);
  v.object("added_mass", c.added_mass);
  v.object("current", c.current);
  v.object("disturbance", c.disturbance);
  v.object("sensors", c.sensors);
  v.object("actuators", c.actuators);
}

template <class V>
void visit(V& v, Config& c) {
  v.choice("controller", c.controller,
           Options<ControllerKind>{{"pid", ControllerKind::kPid},
                                   {"adaptive", ControllerKind::kAdaptive}});
  v.object("vehicle", c.vehicle);
  v.object("controllers", c.controllers);
  v.object("tank", c.tank);
  v.object("physics", c.physics);
  v.object("plant", c.plant);
  v.object("scenario", c.scenario);
}

template <class T>
void Writer::object(const char* key, T& sub) {
  Writer w(out_[key]);
  visit(w, sub);
}

template <class T>
void Writer::list(const char* key, std::vector<T>& items, size_t, size_t, const char*, const char*) {
  Json a = Json::array();
  for (auto& item : items) {
    Json row;
    Writer w(row);
    visit(w, item);
    a.push_back(row);
  }
  out_[key] = a;
}

template <class T>
void Reader::object(const char* key, T& sub) {
  const Json* v = take(key);
  if (!v) return;
  Reader r(*v, join(path_, key));
  visit(r, sub);
  r.finish();
}

template <class T>
void Reader::list(const char* key, std::vector<T>& items, size_t min, size_t max, const char* noun,
                  const char* shape) {
  const Json* v = take(key);
  if (!v) return;
  const std::string field = join(path_, key);
  if (!v->is_array() || v->size() < min || v->size() > max) {
    fail(field, "= " + show(*v) + " is not a list of " + noun + "; valid: " +
                    std::to_string(min) + " to " + std::to_string(max) + " objects " + shape);
  }
  // Each item starts from the type's defaults: a key left out keeps its default.
  std::vector<T> out(v->size());
  for (size_t i = 0; i < v->size(); ++i) {
    Reader r((*v)[i], field + "[" + std::to_string(i) + "]");
    visit(r, out[i]);
    r.finish();
  }
  items = std::move(out);
}

template <class T>
Json write(T& value) {
  Json j;
  Writer w(j);
  visit(w, value);
  return j;
}

template <class T>
T read(const Json& j, T value, const std::string& path) {
  Reader r(j, path);
  visit(r, value);
  r.finish();
  return value;
}

// ---------------------------------------------------------------------------------------------
// Values that follow the vehicle unless the config sets them (MODEL.md): I-hat and Theta_max

template <class T>
struct VehicleDefault {
  const char* path;       // the value's path in a config document
  const char* from_path;  // its "_from" key: vehicle | explicit
  const char* source;     // what of the vehicle it is, for messages
  T (*of)(const VehicleConfig&);
  T& (*value)(Config&);
  ValueSource& (*from)(Config&);
};

template <class F>
void for_each_vehicle_default(F&& f) {
  f(VehicleDefault<Vec3>{
      "controllers.pid.inertia_estimate", "controllers.pid.inertia_estimate_from",
      "vehicle.inertia", inertia_estimate_of,
      [](Config& c) -> Vec3& { return c.controllers.pid.inertia_estimate_kgm2; },
      [](Config& c) -> ValueSource& { return c.controllers.pid.inertia_estimate_from; }});
  f(VehicleDefault<Vec6>{
      "controllers.adaptive.theta_max", "controllers.adaptive.theta_max_from",
      "4 x (vehicle.inertia, vehicle.damping_quadratic)", theta_max_of,
      [](Config& c) -> Vec6& { return c.controllers.adaptive.theta_max; },
      [](Config& c) -> ValueSource& { return c.controllers.adaptive.theta_max_from; }});
  f(VehicleDefault<double>{
      "controllers.pid.buoyancy_estimate_N", "controllers.pid.buoyancy_estimate_from",
      "the weight vehicle.mass x 9.81", weight_of,
      [](Config& c) -> double& { return c.controllers.pid.buoyancy_estimate_N; },
      [](Config& c) -> ValueSource& { return c.controllers.pid.buoyancy_estimate_from; }});
  f(VehicleDefault<double>{
      "plant.hydrostatics.buoyancy_N", "plant.hydrostatics.buoyancy_from",
      "the weight vehicle.mass x 9.81", weight_of,
      [](Config& c) -> double& { return c.plant.hydrostatics.buoyancy_N; },
      [](Config& c) -> ValueSource& { return c.plant.hydrostatics.buoyancy_from; }});
}

template <int N>
Json numbers(const Eigen::Matrix<double, N, 1>& x) {
  Json a = Json::array();
  for (int i = 0; i < N; ++i) a.push_back(x[i]);
  return a;
}
Json numbers(double x) { return x; }

// The member that a dotted path of object keys reaches, or null.
const Json* member_at(const Json& doc, const std::string& path) {
  const Json* node = &doc;
  std::stringstream parts(path);
  for (std::string key; std::getline(parts, key, '.');) {
    if (!node->is_object()) return nullptr;
    auto it = node->find(key);
    if (it == node->end()) return nullptr;
    node = &*it;
  }
  return node;
}
Json* member_at(Json& doc, const std::string& path) {
  return const_cast<Json*>(member_at(std::as_const(doc), path));
}

// Whether writing `value` at `path` (dotted; empty: the whole document) reaches `target`: a write
// at or under the target does, one above it when the value holds the rest of the path.
bool writes(const std::string& path, const Json& value, const std::string& target) {
  if (path.empty()) return member_at(value, target) != nullptr;
  if (!config_paths_overlap(path, target)) return false;
  return path.size() >= target.size() || member_at(value, target.substr(path.size() + 1));
}

}  // namespace
namespace detail {
// Keeps a config document's vehicle-following values in step after `value` was written at `path`
// (a --set, a merged file). A value written without its "_from" key becomes explicit; a value
// still marked "vehicle" and not written takes the document's vehicle's (when the vehicle reads;
// when it does not, the reader reports the vehicle). A value written together with "vehicle" is
// left as it is, for config_from_json to check.
void settle_vehicle_defaults(Json& doc, const std::string& path, const Json& value) {
  std::optional<VehicleConfig> vehicle;
  bool vehicle_read = false;
  for_each_vehicle_default([&](const auto& d) {
    Json* from = member_at(doc, d.from_path);
    Json* x = member_at(doc, d.path);
    if (!from) return;
    const bool wrote_value = writes(path, value, d.path);
    if (wrote_value && !writes(path, value, d.from_path)) {
      *from = "explicit";
      return;
    }
    if (wrote_value || !x || *from != "vehicle") return;
    if (!vehicle_read) {
      vehicle_read = true;
      if (const Json* v = member_at(doc, "vehicle")) {
        try {
          vehicle = read(*v, VehicleConfig{}, "vehicle");
        } catch (const ConfigError&) {
        }
      }
    }
    if (vehicle) *x = numbers(d.of(*vehicle));
  });
}
}  // namespace detail
namespace {

// The vehicle-following values as a document states them: "_from": "vehicle" gives the vehicle's
// (the document may repeat them, as a resolved config does, but not contradict them); values
// given without a "_from" key are the document's own.
void resolve_vehicle_defaults(const Json& j, Config& c) {
  for_each_vehicle_default([&](const auto& d) {
    const bool has_value = member_at(j, d.path) != nullptr;
    ValueSource& from = d.from(c);
    if (has_value && !member_at(j, d.from_path)) from = ValueSource::kExplicit;
    if (from != ValueSource::kVehicle) return;
    const auto of_vehicle = d.of(c.vehicle);
    if (has_value && d.value(c) != of_vehicle) {
      fail(d.path, "= " + show(numbers(d.value(c))) + " differs from " + d.source + " = " +
                       show(numbers(of_vehicle)) + " while " + d.from_path +
                       " = vehicle; valid: the vehicle's values, or " + d.from_path +
                       " = explicit");
    }
    d.value(c) = of_vehicle;
  });
}

// A value marked as the vehicle's that is not (a Config built in code with another vehicle) is
// written as explicit: the resolved config says what runs.
void mark_stale_vehicle_defaults(Config& c) {
  for_each_vehicle_default([&](const auto& d) {
    if (d.from(c) == ValueSource::kVehicle && d.value(c) != d.of(c.vehicle))
      d.from(c) = ValueSource::kExplicit;
  });
}

}  // namespace
namespace detail {
Json parse_file(const std::filesystem::path& file) {
  if (!std::filesystem::is_regular_file(file))
    throw ConfigError(file.string(), "config error: " + file.string() + " is not a file");
  try {
    if (auto j = parse_json_file(file)) return *j;
  } catch (const JsonTextError& e) {  // not JSON, too deep, a duplicate key, number overflow
    throw ConfigError(file.string(), "config error: " + file.string() + " is not valid JSON: " +
                                         e.what());
  }
  throw ConfigError(file.string(), "config error: cannot read " + file.string());
}
}  // namespace detail
namespace {

}  // namespace

// -----------------------------------------------------------------------------------------------

Json to_json(const Config& c) {
  Config copy = c;
  mark_stale_vehicle_defaults(copy);
  return write(copy);
}
Json to_json(const PidGains& g) {
  PidGains copy = g;
  return write(copy);
}
Json to_json(const AdaptiveGains& g) {
  AdaptiveGains copy = g;
  return write(copy);
}

PidGains pid_gains_from_json(const Json& j, const PidGains& base, const std::string& path) {
  PidGains g = read(j, base, path);
  if (g.inertia_estimate_kgm2 != base.inertia_estimate_kgm2)
    g.inertia_estimate_from = ValueSource::kExplicit;
  if (g.buoyancy_estimate_N != base.buoyancy_estimate_N)
    g.buoyancy_estimate_from = ValueSource::kExplicit;
  return g;
}
AdaptiveGains adaptive_gains_from_json(const Json& j, const AdaptiveGains& base,
                                       const std::string& path) {
  AdaptiveGains g = read(j, base, path);
  if (g.theta_max != base.theta_max) g.theta_max_from = ValueSource::kExplicit;
  for (int i = 0; i < 6; ++i) {
    if (g.theta0[i] > g.theta_max[i]) {
      fail(path + ".theta0[" + std::to_string(i) + "]",
           "= " + fmt_num(g.theta0[i]) + " is above theta_max; valid: [0, " +
               fmt_num(g.theta_max[i]) + "]");
    }
  }
  return g;
}

PlantConfig plant_from_json(const Json& j, const PlantConfig& base, const VehicleConfig& vehicle,
                            const std::string& path) {
  PlantConfig p = read(j, base, path);
  const Json* h = j.is_object() && j.contains("hydrostatics") ? &j["hydrostatics"] : nullptr;
  const bool set_b = h && h->is_object() && h->contains("buoyancy_N");
  const bool set_from = h && h->is_object() && h->contains("buoyancy_from");
  if (set_b && !set_from) p.hydrostatics.buoyancy_from = ValueSource::kExplicit;
  if (p.hydrostatics.buoyancy_from == ValueSource::kVehicle) {
    if (set_b && p.hydrostatics.buoyancy_N != weight_of(vehicle)) {
      fail(path + ".hydrostatics.buoyancy_N",
           "= " + fmt_num(p.hydrostatics.buoyancy_N) + " differs from the weight " +
               fmt_num(weight_of(vehicle)) + " N while buoyancy_from = vehicle; valid: the weight, "
               "or buoyancy_from = explicit");
    }
    p.hydrostatics.buoyancy_N = weight_of(vehicle);
  }
  validate_plant(p, path);
  return p;
}

Json to_json(const PlantConfig& p) {
  PlantConfig copy = p;
  return write(copy);
}

std::vector<ScheduleRow> schedule_from_json(const Json& j, const std::string& path) {
  // The rows visitor expects an object holding the list; wrap it so the path reads naturally.
  std::vector<ScheduleRow> rows;
  const auto dot = path.rfind('.');
  const std::string parent = dot == std::string::npos ? "" : path.substr(0, dot);
  const std::string key = dot == std::string::npos ? path : path.substr(dot + 1);
  Json holder = Json::object();
  holder[key] = j;
  Reader r(holder, parent);
  r.list(key.c_str(), rows, 1, kMaxScheduleRows, "rows", kScheduleRowShape);
  return rows;
}

SmoothingConfig smoothing_from_json(const Json& j, const SmoothingConfig& base,
                                    const std::string& path) {
  return read(j, base, path);
}

ScheduleRow schedule_row_from_json(const Json& j, const ScheduleRow& base, const std::string& path) {
  return read(j, base, path);
}

Json to_json(const std::vector<ScheduleRow>& rows) {
  std::vector<ScheduleRow> copy = rows;
  Json holder;
  Writer w(holder);
  schedule_rows(w, copy, "rows");
  return holder["rows"];
}

Json to_json(const SmoothingConfig& s) {
  SmoothingConfig copy = s;
  return write(copy);
}

Config config_from_json(const Json& j) {
  Config c = read(j, Config{}, "");
  resolve_vehicle_defaults(j, c);
  validate(c);
  return c;
}


void merge_checked(Json& base, const Json& patch, const std::string& origin,
                   const std::string& path) {
  if (!patch.is_object()) {
    fail(path.empty() ? origin : path, "= " + show(patch) + " is not an object (in " + origin + ")");
  }
  for (auto it = patch.begin(); it != patch.end(); ++it) {
    auto target = base.find(it.key());
    if (target == base.end()) {
      std::vector<std::string> known;
      for (auto k = base.begin(); k != base.end(); ++k) known.push_back(k.key());
      fail_unknown_key(path, it.key(), known, origin);
    }
    if (target->is_object() && it.value().is_object()) {
      merge_checked(*target, it.value(), origin, join(path, it.key()));
    } else {
      *target = it.value();  // type and range are checked by the reader afterwards
    }
  }
}

}  // namespace auvtune::io
