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
      {"t", "s", [](const S& s, int) { return s.t_s; }, false, true, true},
      {"x", "m", [](const S& s, int) { return s.x.p_N_m.x(); }, false, true, true},  // NED position
      {"y", "m", [](const S& s, int) { return s.x.p_N_m.y(); }, false, true, true},
      {"z", "m", [](const S& s, int) { return s.x.p_N_m.z(); }, false, true, true},
      {"u", "m/s", [](const S& s, int) { return s.x.v_B_mps.x(); }, false, true, true},  // body velocity
      {"v", "m/s", [](const S& s, int) { return s.x.v_B_mps.y(); }, false, true, true},
      {"w", "m/s", [](const S& s, int) { return s.x.v_B_mps.z(); }, false, true, true},
      {"phi", "deg", [](const S& s, int) { return s.euler_rad.x() * kDeg; }, false, true, true},  // ZYX
      {"theta", "deg", [](const S& s, int) { return s.euler_rad.y() * kDeg; }, false, true, true},
      {"psi", "deg", [](const S& s, int) { return s.euler_rad.z() * kDeg; }, false, true, true},
      {"p", "rad/s", [](const S& s, int) { return s.x.w_B_radps.x(); }, false, true, true},  // body rates
      {"q", "rad/s", [](const S& s, int) { return s.x.w_B_radps.y(); }, false, true, true},
      {"r", "rad/s", [](const S& s, int) { return s.x.w_B_radps.z(); }, false, true, true},
      {"tau_x", "N m", [](const S& s, int) { return s.tau_B_Nm.x(); }, false, true, true},  // saturated
      {"tau_y", "N m", [](const S& s, int) { return s.tau_B_Nm.y(); }, false, true, true},
      {"tau_z", "N m", [](const S& s, int) { return s.tau_B_Nm.z(); }, false, true, true},
      {"phi_d", "deg", [](const S& s, int) { return s.euler_d_rad.x() * kDeg; }, false, true, true},
      {"theta_d", "deg", [](const S& s, int) { return s.euler_d_rad.y() * kDeg; }, false, true, true},
      {"psi_d", "deg", [](const S& s, int) { return s.euler_d_rad.z() * kDeg; }, false, true, true},
      {"err_deg", "deg", [](const S& s, int) { return s.err_rad * kDeg; }, false, true, true},  // geodesic
      {"qw", "", [](const S& s, int) { return s.x.q_NB.w(); }, false, false, true},  // body to NED
      {"qx", "", [](const S& s, int) { return s.x.q_NB.x(); }, false, false, true},
      {"qy", "", [](const S& s, int) { return s.x.q_NB.y(); }, false, false, true},
      {"qz", "", [](const S& s, int) { return s.x.q_NB.z(); }, false, false, true},
      {"contact", "", [](const S& s, int) { return s.contact ? 1.0 : 0.0; }, true, true, true},
      {"segment", "", [](const S& s, int) { return static_cast<double>(s.setpoint.segment); }, true, false, false},
  };
  return columns;
}

std::vector<SampleColumn> sample_columns(const PlantConfig& p) {
  std::vector<SampleColumn> cols = sample_columns();
  auto add = [&](std::string name, const char* unit, double (*value)(const S&, int), int arg = 0) {
    cols.push_back({std::move(name), unit, value, false, true, true, arg});
  };
  if (p.sensors.enabled) {  // what the controller saw, next to the true phi ... r
    // Euler angles of the measured attitude, computed here (the loop does not need them).
    add("phi_m", "deg", [](const S& s, int k) { return euler_zyx_from_quat(s.plant.measured.q_NB)[k] * kDeg; }, 0);
    add("theta_m", "deg", [](const S& s, int k) { return euler_zyx_from_quat(s.plant.measured.q_NB)[k] * kDeg; }, 1);
    add("psi_m", "deg", [](const S& s, int k) { return euler_zyx_from_quat(s.plant.measured.q_NB)[k] * kDeg; }, 2);
    add("p_m", "rad/s", [](const S& s, int) { return s.plant.measured.w_B_radps.x(); });
    add("q_m", "rad/s", [](const S& s, int) { return s.plant.measured.w_B_radps.y(); });
    add("r_m", "rad/s", [](const S& s, int) { return s.plant.measured.w_B_radps.z(); });
  }
  if (p.thrusters()) {
    const int n = static_cast<int>(p.actuators.thrusters.size());
    for (int i = 0; i < n; ++i) {
      std::string name = std::to_string(i + 1);  // (not "f" + ...: GCC 12 warns wrongly there)
      name.insert(name.begin(), 'f');
      add(std::move(name), "N", [](const S& s, int k) { return s.plant.thrust_N[k]; }, i);
    }
    add("tau_dem_x", "N m", [](const S& s, int) { return s.plant.tau_demanded_B_Nm.x(); });
    add("tau_dem_y", "N m", [](const S& s, int) { return s.plant.tau_demanded_B_Nm.y(); });
    add("tau_dem_z", "N m", [](const S& s, int) { return s.plant.tau_demanded_B_Nm.z(); });
    add("tau_ach_x", "N m", [](const S& s, int) { return s.plant.tau_achieved_B_Nm.x(); });
    add("tau_ach_y", "N m", [](const S& s, int) { return s.plant.tau_achieved_B_Nm.y(); });
    add("tau_ach_z", "N m", [](const S& s, int) { return s.plant.tau_achieved_B_Nm.z(); });
  }
  if (p.disturbance.any()) {
    add("tau_dist_x", "N m", [](const S& s, int) { return s.plant.tau_disturbance_B_Nm.x(); });
    add("tau_dist_y", "N m", [](const S& s, int) { return s.plant.tau_disturbance_B_Nm.y(); });
    add("tau_dist_z", "N m", [](const S& s, int) { return s.plant.tau_disturbance_B_Nm.z(); });
  }
  if (p.current.enabled) {
    add("vc_n", "m/s", [](const S& s, int) { return s.plant.v_current_N_mps.x(); });
    add("vc_e", "m/s", [](const S& s, int) { return s.plant.v_current_N_mps.y(); });
    add("vc_d", "m/s", [](const S& s, int) { return s.plant.v_current_N_mps.z(); });
  }
  return cols;
}

std::string csv_header(const std::vector<SampleColumn>& columns) {
  std::string h;
  for (const auto& c : columns) {
    if (!c.in_csv) continue;
    if (!h.empty()) h += ',';
    h += c.name;
  }
  return h;
}

const std::string& csv_header() {
  static const std::string header = csv_header(sample_columns());
  return header;
}

}  // namespace auvtune::io
