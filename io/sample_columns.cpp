#include "io/sample_columns.hpp"

#include <numbers>

namespace auvtune::io {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
using S = ControlSample;

}  // namespace

const std::vector<SampleColumn>& sample_columns() {
  // name, unit, value, integer, in_csv, in_batch
  static const std::vector<SampleColumn> columns = {
      {"t", "s", [](const S& s) { return s.t_s; }, false, true, true},
      {"x", "m", [](const S& s) { return s.x.p_N_m.x(); }, false, true, true},  // NED position
      {"y", "m", [](const S& s) { return s.x.p_N_m.y(); }, false, true, true},
      {"z", "m", [](const S& s) { return s.x.p_N_m.z(); }, false, true, true},
      {"u", "m/s", [](const S& s) { return s.x.v_B_mps.x(); }, false, true, true},  // body velocity
      {"v", "m/s", [](const S& s) { return s.x.v_B_mps.y(); }, false, true, true},
      {"w", "m/s", [](const S& s) { return s.x.v_B_mps.z(); }, false, true, true},
      {"phi", "deg", [](const S& s) { return s.euler_rad.x() * kDeg; }, false, true, true},  // ZYX
      {"theta", "deg", [](const S& s) { return s.euler_rad.y() * kDeg; }, false, true, true},
      {"psi", "deg", [](const S& s) { return s.euler_rad.z() * kDeg; }, false, true, true},
      {"p", "rad/s", [](const S& s) { return s.x.w_B_radps.x(); }, false, true, true},  // body rates
      {"q", "rad/s", [](const S& s) { return s.x.w_B_radps.y(); }, false, true, true},
      {"r", "rad/s", [](const S& s) { return s.x.w_B_radps.z(); }, false, true, true},
      {"tau_x", "N m", [](const S& s) { return s.tau_B_Nm.x(); }, false, true, true},  // saturated
      {"tau_y", "N m", [](const S& s) { return s.tau_B_Nm.y(); }, false, true, true},
      {"tau_z", "N m", [](const S& s) { return s.tau_B_Nm.z(); }, false, true, true},
      {"phi_d", "deg", [](const S& s) { return s.euler_d_rad.x() * kDeg; }, false, true, true},
      {"theta_d", "deg", [](const S& s) { return s.euler_d_rad.y() * kDeg; }, false, true, true},
      {"psi_d", "deg", [](const S& s) { return s.euler_d_rad.z() * kDeg; }, false, true, true},
      {"err_deg", "deg", [](const S& s) { return s.err_rad * kDeg; }, false, true, true},  // geodesic
      {"qw", "", [](const S& s) { return s.x.q_NB.w(); }, false, false, true},  // body to NED
      {"qx", "", [](const S& s) { return s.x.q_NB.x(); }, false, false, true},
      {"qy", "", [](const S& s) { return s.x.q_NB.y(); }, false, false, true},
      {"qz", "", [](const S& s) { return s.x.q_NB.z(); }, false, false, true},
      {"contact", "", [](const S& s) { return s.contact ? 1.0 : 0.0; }, true, true, true},
      {"segment", "", [](const S& s) { return static_cast<double>(s.setpoint.segment); }, true, false, false},
  };
  return columns;
}

const std::string& csv_header() {
  static const std::string header = [] {
    std::string h;
    for (const auto& c : sample_columns()) {
      if (!c.in_csv) continue;
      if (!h.empty()) h += ',';
      h += c.name;
    }
    return h;
  }();
  return header;
}

}  // namespace auvtune::io
