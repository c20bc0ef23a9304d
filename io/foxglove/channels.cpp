#include "io/foxglove/channels.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "io/results_json.hpp"

namespace auvtune::io::foxglove {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// The text of one number, formatted once and copied into every message that carries it.
struct Num {
  char s[32];
  unsigned char n = 0;
  std::string_view view() const { return {s, n}; }
};

// Shortest round-trip text: the reader's double is the engine's double (the Euler angles of the
// attitude, which the run CSV prints too, so that the two agree exactly).
void format_exact(Num& out, double v) {
  if (!std::isfinite(v)) {  // JSON has no NaN or infinity
    std::memcpy(out.s, "null", 4);
    out.n = 4;
    return;
  }
  const auto r = std::to_chars(out.s, out.s + sizeof out.s, v);
  out.n = static_cast<unsigned char>(r.ptr - out.s);
}

// "00" to "99", two digits at a time.
constexpr std::array<char, 200> make_digit_pairs() {
  std::array<char, 200> t{};
  for (int i = 0; i < 100; ++i) {
    t[2 * i] = static_cast<char>('0' + i / 10);
    t[2 * i + 1] = static_cast<char>('0' + i % 10);
  }
  return t;
}
constexpr std::array<char, 200> kDigitPairs = make_digit_pairs();
inline void two_digits(char* p, std::uint32_t v) { std::memcpy(p, &kDigitPairs[2 * v], 2); }

// At most 9 decimals, trailing zeros dropped ("0.4", "-12", "0.000046258"): nanometres,
// nanoradians, nano-newton-metres, a fraction of the cost and half the bytes of the shortest
// round-trip text (a recording at 1 kHz is mostly numbers). Rounded half away from zero from
// |v| * 1e9; beyond 9e9 the shortest text.
void format(Num& out, double v) {
  const double a = std::fabs(v);
  if (!(a < 9e9)) return format_exact(out, v);  // (and NaN)
  const auto n = static_cast<std::uint64_t>(a * 1e9 + 0.5);
  char* p = out.s;
  if (n == 0) {
    *p = '0';
    out.n = 1;
    return;
  }
  if (v < 0) *p++ = '-';
  const std::uint64_t whole = n / 1000000000u;
  std::uint32_t frac = static_cast<std::uint32_t>(n - whole * 1000000000u);
  if (whole < 10)  // (most numbers here: quaternions, rates, metres near the origin)
    *p++ = static_cast<char>('0' + whole);
  else
    p = std::to_chars(p, out.s + sizeof out.s, whole).ptr;
  if (frac != 0) {
    // The nine decimals, then back over the trailing zeros (there is a non-zero one).
    char* d = p + 1;
    *p = '.';
    d[0] = static_cast<char>('0' + frac / 100000000u);
    frac %= 100000000u;
    two_digits(d + 1, frac / 1000000u);
    frac %= 1000000u;
    two_digits(d + 3, frac / 10000u);
    frac %= 10000u;
    two_digits(d + 5, frac / 100u);
    two_digits(d + 7, frac % 100u);
    p = d + 9;
    while (p[-1] == '0') --p;
  }
  out.n = static_cast<unsigned char>(p - out.s);
}

// Appends JSON text to a message's buffer through a pointer, growing the buffer only when the
// next piece might not fit. Keys and punctuation are literals of the callers.
class Out {
 public:
  explicit Out(detail::Text& t) : t_(t) {
    if (t_.bytes.size() < kInitial) t_.bytes.resize(kInitial);
    p_ = t_.bytes.data();
    end_ = p_ + t_.bytes.size();
  }
  ~Out() { t_.size = static_cast<std::size_t>(p_ - t_.bytes.data()); }
  Out(const Out&) = delete;
  Out& operator=(const Out&) = delete;

  // A string literal: its length is known here, so the copy is a few moves.
  template <std::size_t N>
  [[gnu::always_inline]] Out& lit(const char (&t)[N]) {
    return put(t, N - 1);
  }
  Out& lit(std::string_view t) { return put(t.data(), t.size()); }
  // The whole Num is copied (a fixed 32 bytes, no call) and the cursor moves by its length.
  [[gnu::always_inline]] Out& num(const Num& n) {
    room(sizeof n.s);
    std::memcpy(p_, n.s, sizeof n.s);
    p_ += n.n;
    return *this;
  }
  Out& num(double v) {
    Num n;
    format(n, v);
    return num(n);
  }
  Out& integer(long long v) {
    room(24);
    p_ = std::to_chars(p_, end_, v).ptr;
    return *this;
  }
  Out& boolean(bool b) { return b ? lit("true") : lit("false"); }
  // {"sec":S,"nsec":N}
  Out& stamp(std::uint64_t t_ns) {
    lit("{\"sec\":").integer(static_cast<long long>(t_ns / 1000000000u));
    return lit(",\"nsec\":").integer(static_cast<long long>(t_ns % 1000000000u)).lit("}");
  }
  // {"k0":a,"k1":b,"k2":c}, keys given as `{"k0":`, `,"k1":`, `,"k2":`.
  template <std::size_t N0, std::size_t N1, std::size_t N2>
  Out& three(const char (&k0)[N0], const char (&k1)[N1], const char (&k2)[N2], const Num* v) {
    return lit(k0).num(v[0]).lit(k1).num(v[1]).lit(k2).num(v[2]).lit("}");
  }
  template <std::size_t N0, std::size_t N1, std::size_t N2>
  Out& three(const char (&k0)[N0], const char (&k1)[N1], const char (&k2)[N2], const Vec3& v) {
    Num n[3];
    for (int i = 0; i < 3; ++i) format(n[i], v[i]);
    return three(k0, k1, k2, n);
  }
  Out& xyz(const Vec3& v) { return three("{\"x\":", ",\"y\":", ",\"z\":", v); }

 private:
  // More than a per-sample message needs (/auv/state is ~760 bytes); grown if ever short.
  static constexpr std::size_t kInitial = 1024;
  // Inlined (GCC would call it) so that a literal's copy has a known length.
  [[gnu::always_inline]] Out& put(const char* t, std::size_t n) {
    room(n);
    std::memcpy(p_, t, n);
    p_ += n;
    return *this;
  }
  [[gnu::always_inline]] void room(std::size_t n) {
    if (static_cast<std::size_t>(end_ - p_) < n) grow(n);
  }
  [[gnu::noinline]] void grow(std::size_t n) {
    const std::size_t used = static_cast<std::size_t>(p_ - t_.bytes.data());
    t_.bytes.resize(std::max(2 * t_.bytes.size(), used + n));
    p_ = t_.bytes.data() + used;
    end_ = t_.bytes.data() + t_.bytes.size();
  }

  detail::Text& t_;
  char* p_;
  char* end_;
};

constexpr std::array<ChannelSpec, kChannelCount> kSpecs = {{
    {Channel::kState, "/auv/state", "auvtune.State"},
    {Channel::kSetpoint, "/auv/setpoint", "auvtune.Setpoint"},
    {Channel::kMetrics, "/auv/metrics", "auvtune.SegmentMetrics"},
    {Channel::kThetaHat, "/auv/theta_hat", "auvtune.ThetaHat"},
    {Channel::kThrusters, "/auv/thrusters", "auvtune.Thrusters"},
    {Channel::kEvents, "/auv/events", "foxglove.Log"},
    {Channel::kTf, "/tf", "foxglove.FrameTransform"},
    {Channel::kScene, "/scene", "foxglove.SceneUpdate"},
}};

Json stamp_json(std::uint64_t t_ns) {
  return {{"sec", t_ns / 1000000000u}, {"nsec", t_ns % 1000000000u}};
}

}  // namespace

const std::array<ChannelSpec, kChannelCount>& channel_specs() { return kSpecs; }

const ChannelSpec& spec(Channel c) { return kSpecs.at(static_cast<int>(c)); }

std::vector<Channel> channels_of(const Config& cfg) {
  std::vector<Channel> v;
  for (const ChannelSpec& s : kSpecs) {
    if (s.id == Channel::kThetaHat && cfg.controller != ControllerKind::kAdaptive) continue;
    if (s.id == Channel::kThrusters && !cfg.plant.thrusters()) continue;
    v.push_back(s.id);
  }
  return v;
}

std::uint64_t time_ns(double t_s) {
  if (!(t_s > 0.0)) return 0;  // (and NaN)
  const double ns = std::round(t_s * 1e9);
  return ns >= 1.8e19 ? std::numeric_limits<std::uint64_t>::max() : static_cast<std::uint64_t>(ns);
}

SampleEncoder::SampleEncoder(const Config& cfg) { reconfigure(cfg); }

void SampleEncoder::reconfigure(const Config& cfg) {
  sensors_ = cfg.plant.sensors.enabled;
  disturbance_ = cfg.plant.disturbance.any();
  current_ = cfg.plant.current.enabled;
  adaptive_ = cfg.controller == ControllerKind::kAdaptive;
  // Where the simulation fills the plant's torques (simulation.cpp): otherwise the demanded and
  // achieved torque are the command itself.
  actuators_modelled_ = cfg.plant.thrusters() ||
                        cfg.plant.actuators.torque_limit_Nm < cfg.controllers.torque_limit_Nm;
  thrusters_count_ =
      cfg.plant.thrusters() ? static_cast<int>(cfg.plant.actuators.thrusters.size()) : 0;
  theta_hat_.size = 0;
  thrusters_.size = 0;
}

void SampleEncoder::encode(const ControlSample& s, const ControllerTelemetry& c) {
  t_ns_ = time_ns(s.t_s) + offset_ns_;
  // The numbers that two messages share, once each.
  Num t, pos[3], q[4], qd[4], eul[3], euld[3];
  format(t, s.t_s);
  for (int i = 0; i < 3; ++i) {
    format(pos[i], s.x.p_N_m[i]);
    // The CSV's expression (sample_columns.cpp), so both print the same double.
    format_exact(eul[i], s.euler_rad[i] * kDeg);
    format_exact(euld[i], s.euler_d_rad[i] * kDeg);
  }
  const Quat& qb = s.x.q_NB;
  const Quat& qdes = s.setpoint.attitude.q_ND;
  format(q[0], qb.w()), format(q[1], qb.x()), format(q[2], qb.y()), format(q[3], qb.z());
  format(qd[0], qdes.w()), format(qd[1], qdes.x()), format(qd[2], qdes.y()),
      format(qd[3], qdes.z());
  {
    Out o(stamp_);  // the start of every auvtune.* message (the time is the log time too)
    o.lit("{\"t\":").num(t);
  }
  const Vec3& demanded = actuators_modelled_ ? s.plant.tau_demanded_B_Nm : s.tau_B_Nm;
  const Vec3& achieved = actuators_modelled_ ? s.plant.tau_achieved_B_Nm : s.tau_B_Nm;

  {
    Out o(state_);
    o.lit(stamp_.view()).lit(",\"segment\":").integer(s.setpoint.segment);
    o.lit(",\"attitude\":{\"quaternion\":{\"w\":").num(q[0]).lit(",\"x\":").num(q[1]);
    o.lit(",\"y\":").num(q[2]).lit(",\"z\":").num(q[3]).lit("},\"euler_deg\":");
    o.three("{\"roll\":", ",\"pitch\":", ",\"yaw\":", eul);
    o.lit("},\"attitude_desired\":{\"euler_deg\":");
    o.three("{\"roll\":", ",\"pitch\":", ",\"yaw\":", euld);
    o.lit("},\"error_deg\":").num(s.err_rad * kDeg);
    o.lit(",\"rates_radps\":").three("{\"p\":", ",\"q\":", ",\"r\":", s.x.w_B_radps);
    o.lit(",\"position_m\":").three("{\"x\":", ",\"y\":", ",\"z\":", pos);
    o.lit(",\"velocity_mps\":").three("{\"u\":", ",\"v\":", ",\"w\":", s.x.v_B_mps);
    o.lit(",\"torque_Nm\":").xyz(s.tau_B_Nm);
    o.lit(",\"torque_demanded_Nm\":").xyz(demanded);
    o.lit(",\"torque_achieved_Nm\":").xyz(achieved);
    o.lit(",\"contact\":").boolean(s.contact).lit(",\"saturated\":").boolean(s.saturated);
    if (sensors_) {
      o.lit(",\"measured\":{\"euler_deg\":");
      o.three("{\"roll\":", ",\"pitch\":", ",\"yaw\":",
              Vec3(euler_zyx_from_quat(s.plant.measured.q_NB) * kDeg));
      o.lit(",\"rates_radps\":").three("{\"p\":", ",\"q\":", ",\"r\":", s.plant.measured.w_B_radps);
      o.lit("}");
    }
    if (disturbance_) o.lit(",\"torque_disturbance_Nm\":").xyz(s.plant.tau_disturbance_B_Nm);
    if (current_)
      o.lit(",\"current_ned_mps\":")
          .three("{\"n\":", ",\"e\":", ",\"d\":", s.plant.v_current_N_mps);
    o.lit("}");
  }
  {
    const Quat& qt = s.setpoint.q_target_ND;
    Out o(setpoint_);
    o.lit(stamp_.view()).lit(",\"segment\":").integer(s.setpoint.segment);
    o.lit(",\"surge_mps\":").num(s.setpoint.u_d_mps);
    o.lit(",\"attitude\":{\"quaternion\":{\"w\":").num(qd[0]).lit(",\"x\":").num(qd[1]);
    o.lit(",\"y\":").num(qd[2]).lit(",\"z\":").num(qd[3]).lit("},\"euler_deg\":");
    o.three("{\"roll\":", ",\"pitch\":", ",\"yaw\":", euld);
    o.lit("},\"rate_radps\":").xyz(s.setpoint.attitude.w_D_radps);
    o.lit(",\"acceleration_radps2\":").xyz(s.setpoint.attitude.dw_D_radps2);
    o.lit(",\"target\":{\"quaternion\":{\"w\":").num(qt.w()).lit(",\"x\":").num(qt.x());
    o.lit(",\"y\":").num(qt.y()).lit(",\"z\":").num(qt.z()).lit("}}}");
  }
  auto transform = [&](detail::Text& out, std::string_view child, const Num* rot) {
    Out o(out);
    o.lit("{\"timestamp\":").stamp(t_ns_).lit(",\"parent_frame_id\":\"").lit(kWorldFrame);
    o.lit("\",\"child_frame_id\":\"").lit(child).lit("\",\"translation\":");
    o.three("{\"x\":", ",\"y\":", ",\"z\":", pos);
    o.lit(",\"rotation\":{\"x\":").num(rot[1]).lit(",\"y\":").num(rot[2]);
    o.lit(",\"z\":").num(rot[3]).lit(",\"w\":").num(rot[0]).lit("}}");
  };
  transform(tf_body_, kBodyFrame, q);
  transform(tf_desired_, kDesiredFrame, qd);

  if (adaptive_) {
    const Vec6& th = c.theta_hat;
    Out o(theta_hat_);
    o.lit(stamp_.view()).lit(",\"theta_hat\":{\"I_xx_kgm2\":").num(th[0]);
    o.lit(",\"a_p_Nms2\":").num(th[1]).lit(",\"I_yy_kgm2\":").num(th[2]);
    o.lit(",\"a_q_Nms2\":").num(th[3]).lit(",\"I_zz_kgm2\":").num(th[4]);
    o.lit(",\"a_r_Nms2\":").num(th[5]).lit("},\"restoring_hat_Nm\":").num(c.restoring_hat_Nm);
    o.lit("}");
  }
  if (thrusters_count_ > 0) {
    Out o(thrusters_);
    o.lit(stamp_.view()).lit(",\"thrust_N\":[");
    for (int i = 0; i < thrusters_count_; ++i) {
      if (i) o.lit(",");
      o.num(s.plant.thrust_N[i]);
    }
    o.lit("],\"at_limit\":[");
    for (int i = 0; i < thrusters_count_; ++i) {
      if (i) o.lit(",");
      o.boolean((s.plant.at_limit_mask >> i) & 1u);
    }
    o.lit("],\"force_achieved_N\":").xyz(s.plant.f_achieved_B_N);
    o.lit(",\"torque_demanded_Nm\":").xyz(s.plant.tau_demanded_B_Nm);
    o.lit(",\"torque_achieved_Nm\":").xyz(s.plant.tau_achieved_B_Nm).lit("}");
  }

  events_.clear();
  if (s.contact != in_contact_) {
    in_contact_ = s.contact;
    events_.push_back(log_message(
        s.t_s, s.contact ? LogLevel::kWarning : LogLevel::kInfo,
        s.contact ? "contact with a tank wall began" : "contact with the tank walls ended"));
  }
}

std::string log_message(double t_s, LogLevel level, std::string_view text) {
  Json j;
  j["timestamp"] = stamp_json(time_ns(t_s));
  j["level"] = static_cast<int>(level);
  j["message"] = text;
  j["name"] = "auvtune";
  j["file"] = "";
  j["line"] = 0;
  // Replacement characters rather than an exception for text that is not UTF-8.
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

std::string segment_metrics_message(const SegmentMetrics& m, ControllerKind controller) {
  Json j;
  j["controller"] = to_string(controller);
  const Json body = to_json(m);
  for (const auto& [k, v] : body.items()) j[k] = v;
  return j.dump();
}

namespace {

std::string base64(std::string_view in) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < in.size()) {
    const bool two = i + 1 < in.size();
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (two ? static_cast<unsigned char>(in[i + 1]) << 8 : 0u);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// The bounding box of an OBJ file's vertices ("v x y z" lines); false if it has none.
bool obj_bounds(std::string_view obj, Vec3& lo, Vec3& hi) {
  lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  bool any = false;
  std::string line;
  size_t pos = 0;
  while (pos < obj.size()) {
    size_t end = obj.find('\n', pos);
    if (end == std::string_view::npos) end = obj.size();
    if (end - pos > 2 && obj[pos] == 'v' && obj[pos + 1] == ' ') {
      line.assign(obj.substr(pos + 2, end - pos - 2));
      const char* p = line.c_str();
      Vec3 v;
      bool ok = true;
      for (int i = 0; i < 3 && ok; ++i) {
        char* e = nullptr;
        v[i] = std::strtod(p, &e);
        ok = e != p && std::isfinite(v[i]);
        p = e;
      }
      if (ok) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
        any = true;
      }
    }
    pos = end + 1;
  }
  return any;
}

Json vec_json(const Vec3& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
Json identity_pose(const Vec3& position) {
  return {{"position", vec_json(position)},
          {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}};
}
Json color(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
Json entity(const std::string& id, std::string_view frame, std::uint64_t t_ns, bool locked) {
  Json e;
  e["timestamp"] = stamp_json(t_ns);
  e["frame_id"] = frame;
  e["id"] = id;
  e["lifetime"] = {{"sec", 0}, {"nsec", 0}};
  e["frame_locked"] = locked;
  e["metadata"] = Json::array();
  for (const char* k :
       {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"})
    e[k] = Json::array();
  return e;
}

}  // namespace

std::string scene_update_message(const Config& cfg, std::string_view mesh_obj, double t_s) {
  const std::uint64_t t_ns = time_ns(t_s);
  // The walls as tank_contacts.cpp builds them: slabs of the wall thickness just outside the
  // inner volume, overlapping at the edges.
  Json tank = entity("tank", kWorldFrame, t_ns, false);
  const Vec3 half_inner = 0.5 * cfg.tank.size_m;
  const double th = cfg.tank.wall_thickness_m;
  for (int axis = 0; axis < 3; ++axis) {
    for (int side : {-1, 1}) {
      Vec3 size = 2.0 * (half_inner + Vec3::Constant(th));
      size[axis] = th;
      Vec3 centre = cfg.tank.center_m;
      centre[axis] += side * (half_inner[axis] + 0.5 * th);
      tank["cubes"].push_back(
          {{"pose", identity_pose(centre)},
           {"size", vec_json(size)},
           {"color", color(0.55, 0.7, 0.8, axis == 2 && side > 0 ? 0.6 : 0.15)}});
    }
  }
  tank["metadata"].push_back(
      {{"key", "inner_size_m"},
       {"value",
        Json::array({cfg.tank.size_m.x(), cfg.tank.size_m.y(), cfg.tank.size_m.z()}).dump()}});

  Json vehicle = entity("vehicle", kBodyFrame, t_ns, true);
  const Vec3& box = cfg.vehicle.size_m;
  vehicle["cubes"].push_back({{"pose", identity_pose(Vec3::Zero())},
                              {"size", vec_json(box)},
                              {"color", color(1.0, 0.55, 0.1, mesh_obj.empty() ? 0.9 : 0.2)}});
  Vec3 lo, hi;
  if (!mesh_obj.empty() && obj_bounds(mesh_obj, lo, hi)) {
    // Scaled per axis to span the collision box, centred on the body origin (scene_renderer).
    const Vec3 extent = (hi - lo).cwiseMax(1e-9);
    const Vec3 scale = box.cwiseQuotient(extent);
    const Vec3 offset = -0.5 * (lo + hi).cwiseProduct(scale);
    vehicle["models"].push_back({{"pose", identity_pose(offset)},
                                 {"scale", vec_json(scale)},
                                 {"color", color(0.9, 0.9, 0.9, 1.0)},
                                 {"override_color", false},
                                 {"url", ""},
                                 {"media_type", "model/obj"},
                                 {"data", base64(mesh_obj)}});
  }
  Json j;
  j["deletions"] = Json::array();
  j["entities"] = Json::array({std::move(tank), std::move(vehicle)});
  return j.dump();
}

}  // namespace auvtune::io::foxglove
