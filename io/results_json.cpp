#include "results_json.hpp"

namespace auvtune::io {
namespace {
Json opt(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }
Json vec(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }
}  // namespace

Json to_json(const AxisMetrics& m) {
  Json j;
  j["defined"] = m.defined;
  j["step_deg"] = m.step_deg;
  // An axis whose setpoint did not change has no step response (MODEL.md): nulls, not zeros.
  j["settling_2pct_s"] = opt(m.settling_2pct_s);
  j["settling_5pct_s"] = opt(m.settling_5pct_s);
  j["rise_s"] = opt(m.rise_s);
  j["overshoot_pct"] = m.defined ? Json(m.overshoot_pct) : Json(nullptr);
  j["steady_state_error_deg"] = m.steady_state_error_deg;
  j["iae_deg_s"] = m.iae_deg_s;
  j["ise_deg2_s"] = m.ise_deg2_s;
  j["itae_deg_s2"] = m.itae_deg_s2;
  return j;
}

Json to_json(const SegmentMetrics& m) {
  Json j;
  j["index"] = m.index;
  j["t_start_s"] = m.t_start_s;
  j["t_end_s"] = m.t_end_s;
  j["target_deg"] = vec(m.target_deg);
  j["settling_2pct_s"] = opt(m.settling_2pct_s);
  j["settling_5pct_s"] = opt(m.settling_5pct_s);
  j["max_overshoot_pct"] = m.any_axis_defined ? Json(m.max_overshoot_pct) : Json(nullptr);
  j["axes"] = Json::object({{"roll", to_json(m.axes[0])},
                            {"pitch", to_json(m.axes[1])},
                            {"yaw", to_json(m.axes[2])}});
  j["geodesic_iae_deg_s"] = m.geodesic_iae_deg_s;
  j["geodesic_ise_deg2_s"] = m.geodesic_ise_deg2_s;
  j["geodesic_itae_deg_s2"] = m.geodesic_itae_deg_s2;
  j["final_error_deg"] = m.final_error_deg;
  j["control_energy_N2m2s"] = m.control_energy_N2m2s;
  j["peak_torque_Nm"] = m.peak_torque_Nm;
  j["peak_torque_axis_Nm"] = vec(m.peak_torque_axis_Nm);
  j["saturated_share"] = m.saturated_share;
  j["contact_share"] = m.contact_share;
  j["samples"] = m.samples;
  return j;
}

Json to_json(const RunMetrics& m) {
  Json j;
  Json segs = Json::array();
  for (const auto& s : m.segments) segs.push_back(to_json(s));
  j["segments"] = segs;
  j["run"] = Json::object({{"geodesic_iae_deg_s", m.geodesic_iae_deg_s},
                           {"geodesic_ise_deg2_s", m.geodesic_ise_deg2_s},
                           {"geodesic_itae_deg_s2", m.geodesic_itae_deg_s2},
                           {"iae_axis_deg_s", vec(m.iae_axis_deg_s)},
                           {"control_energy_N2m2s", m.control_energy_N2m2s},
                           {"peak_torque_Nm", m.peak_torque_Nm},
                           {"saturated_share", m.saturated_share},
                           {"contact_share", m.contact_share},
                           {"max_error_deg", m.max_error_deg},
                           {"samples", m.samples}});
  // Only when the plant has pulses or thrusters: a run of MODEL.md's plant writes what it did.
  if (!m.plant.pulses.empty() || m.plant.thrusters) j["plant"] = to_json(m.plant);
  return j;
}

Json to_json(const PlantMetrics& m) {
  Json pulses = Json::array();
  for (const PulseMetrics& p : m.pulses) {
    pulses.push_back({{"index", p.index},
                      {"t_start_s", p.t_start_s},
                      {"t_end_s", p.t_end_s},
                      {"torque_Nm", vec(p.torque_Nm)},
                      {"error_at_start_deg", p.error_at_start_deg},
                      {"peak_deviation_deg", p.peak_deviation_deg},
                      {"recovery_s", opt(p.recovery_s)},
                      {"recovery_band_deg", PlantMetrics::kRecoveryBand_deg},
                      {"iae_deg_s", p.iae_deg_s},
                      {"complete", p.complete}});
  }
  Json j = {{"pulses", pulses}};
  if (m.thrusters) {
    j["thruster_limit_share"] = m.thruster_limit_share;
    j["any_thruster_limit_share"] = m.any_thruster_limit_share;
  }
  return j;
}

Json engine_report(const RunResult& r, double wall_s, const Config& cfg) {
  Json j;
  j["steps"] = r.steps;
  j["samples"] = r.samples;
  j["wall_s"] = wall_s;
  const double sim_s = static_cast<double>(r.steps) * cfg.physics.dt_s;
  j["sim_s"] = sim_s;
  j["realtime_factor"] = wall_s > 0 ? sim_s / wall_s : 0.0;
  j["diverged"] = r.fault.has_value();
  j["fault"] = r.fault ? Json(*r.fault) : Json(nullptr);
  j["max_penetration_m"] = r.max_penetration_m;
  j["contact_steps"] = r.contact_steps;
  j["bullet_queries"] = r.bullet_queries;
  j["theta_hat_final"] = Json::array();
  for (int i = 0; i < 6; ++i) j["theta_hat_final"].push_back(r.theta_hat_final[i]);
  if (cfg.controller == ControllerKind::kAdaptive && cfg.controllers.adaptive.restoring_term)
    j["restoring_hat_final_Nm"] = r.restoring_hat_final_Nm;
  return j;
}

}  // namespace auvtune::io
