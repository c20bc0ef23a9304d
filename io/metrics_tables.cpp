#include "metrics_tables.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <optional>

#include "plant.hpp"

namespace auvtune::io {
namespace {

std::string fmt(double v, const char* f = "%.3f") {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string fmt_opt(const std::optional<double>& v) {
  return v ? fmt(*v) : std::string("not settled");
}

std::string target_text(const SegmentMetrics& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", s.target_deg[0], s.target_deg[1], s.target_deg[2]);
  return buf;
}

std::string settling_cell(const SegmentMetrics& s, bool two_pct) {
  if (!s.any_axis_defined) return "n/a";
  return fmt_opt(two_pct ? s.settling_2pct_s : s.settling_5pct_s);
}

std::string overshoot_cell(const SegmentMetrics& s) {
  return s.any_axis_defined ? fmt(s.max_overshoot_pct, "%.1f") : std::string("n/a");
}

// printf into a std::string (the rows are wide; a stream of << would hide their shape).
__attribute__((format(printf, 2, 3))) void append(std::string& out, const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  out += buf;
}

}  // namespace

std::string run_table_md(const RunMetrics& m) {
  std::string out =
      "| seg | t (s) | target (phi, theta, psi) deg | settle 2% (s) | settle 5% (s) | "
      "overshoot % | IAE (deg s) | final err (deg) |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : m.segments)
    append(out, "| %d | %g | %s | %s | %s | %s | %.3f | %.3f |\n", s.index, s.t_start_s,
           target_text(s).c_str(), settling_cell(s, true).c_str(),
           settling_cell(s, false).c_str(), overshoot_cell(s).c_str(), s.geodesic_iae_deg_s,
           s.final_error_deg);
  return out;
}

Comparison compare_tables(const RunMetrics& pid, const RunMetrics& adaptive) {
  const auto& P = pid.segments;
  const auto& A = adaptive.segments;
  Comparison c;
  c.table_md =
      "| seg | t (s) | target deg | 2% PID | 2% adaptive | 5% PID | 5% adaptive | "
      "overshoot % PID | overshoot % adaptive | IAE PID | IAE adaptive | energy PID | "
      "energy adaptive | peak Nm PID | peak Nm adaptive | sat % PID | sat % adaptive |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int settled_p = 0, settled_a = 0, defined = 0, both = 0;
  double sum_p = 0, sum_a = 0;
  for (size_t k = 0; k < std::min(P.size(), A.size()); ++k) {
    const auto &p = P[k], &a = A[k];
    append(c.table_md,
           "| %d | %g | %s | %s | %s | %s | %s | %s | %s | %.2f | %.2f | %.1f | %.1f | %.1f | "
           "%.1f | %.1f | %.1f |\n",
           p.index, p.t_start_s, target_text(p).c_str(), settling_cell(p, true).c_str(),
           settling_cell(a, true).c_str(), settling_cell(p, false).c_str(),
           settling_cell(a, false).c_str(), overshoot_cell(p).c_str(), overshoot_cell(a).c_str(),
           p.geodesic_iae_deg_s, a.geodesic_iae_deg_s, p.control_energy_N2m2s,
           a.control_energy_N2m2s, p.peak_torque_Nm, a.peak_torque_Nm, 100 * p.saturated_share,
           100 * a.saturated_share);
    if (!p.any_axis_defined) continue;
    ++defined;
    settled_p += p.settling_2pct_s.has_value();
    settled_a += a.settling_2pct_s.has_value();
    if (p.settling_2pct_s && a.settling_2pct_s) {
      ++both;
      sum_p += *p.settling_2pct_s;
      sum_a += *a.settling_2pct_s;
    }
  }
  const std::string tally = "2 % settling in " + std::to_string(settled_a) + " of " +
                            std::to_string(defined) + " steps for the adaptive controller, " +
                            std::to_string(settled_p) + " of " + std::to_string(defined) +
                            " for the PID";
  const std::string means =
      both > 0 ? "; mean over the " + std::to_string(both) + " both settled: adaptive " +
                     fmt(sum_a / both, "%.2f") + " s, PID " + fmt(sum_p / both, "%.2f") + " s"
               : "";
  if (defined == 0) {
    c.verdict = "no setpoint step in this schedule, nothing to compare";
  } else if (settled_a == 0 && settled_p == 0) {
    c.verdict = "neither controller settles to 2 % in any step";
  } else if (settled_a != settled_p || both == 0 || sum_a != sum_p) {
    const bool adaptive_wins = settled_a != settled_p ? settled_a > settled_p : sum_a < sum_p;
    c.verdict = std::string(adaptive_wins ? "the adaptive controller" : "the intrinsic PID") +
                " settles faster: " + tally + means;
  } else {
    c.verdict = "a tie: " + tally + means;
  }
  return c;
}

std::string plant_summary_md(const PlantConfig& p) {
  std::string out;
  const auto v3 = [](const Vec3& v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%g, %g, %g)", v.x(), v.y(), v.z());
    return std::string(buf);
  };
  if (p.hydrostatics.enabled)
    append(out, "- hydrostatics: buoyancy %.2f N, centre of buoyancy %s m\n", p.hydrostatics.buoyancy_N,
           v3(p.hydrostatics.r_B_m).c_str());
  if (p.added_mass.enabled)
    append(out, "- added mass: A1 %s kg, A2 %s kg m^2\n", v3(p.added_mass.A1_kg).c_str(),
           v3(p.added_mass.A2_kgm2).c_str());
  if (p.current.enabled)
    append(out, "- current: %s m/s NED%s\n", v3(p.current.velocity_ned_mps).c_str(),
           p.current.gauss_markov.sigma > 0 ? ", Gauss-Markov" : "");
  if (p.disturbance.any())
    append(out, "- disturbance torque: bias %s N m, %zu pulses, %zu waves%s\n",
           v3(p.disturbance.bias_Nm).c_str(), p.disturbance.pulses.size(), p.disturbance.wave.size(),
           p.disturbance.random.sigma > 0 ? ", random" : "");
  if (p.sensors.enabled)
    append(out, "- sensors: gyro %g rad/s, bias walk %g rad/s/sqrt(s), attitude %g rad, delay %d samples\n",
           p.sensors.gyro_sigma_radps, p.sensors.gyro_bias_walk_radps_sqrt_s,
           p.sensors.attitude_sigma_rad, p.sensors.delay_samples);
  if (p.thrusters()) {
    const AllocationReport r = allocation_report(p.actuators.thrusters);
    append(out, "- thrusters: %d, configuration matrix rank %d of 6", r.thrusters, r.rank);
    if (!r.unreachable.empty()) {
      out += "; unreachable wrench directions [X, Y, Z, K, M, N]:";
      for (const Wrench6& u : r.unreachable) {
        char buf[160];
        std::snprintf(buf, sizeof buf, " (%.3g, %.3g, %.3g, %.3g, %.3g, %.3g)", u[0], u[1], u[2],
                      u[3], u[4], u[5]);
        out += buf;
      }
    }
    out += "\n";
  } else if (p.actuators.torque_limit_Nm != 50.0) {
    append(out, "- torque box: +-%g N m per axis\n", p.actuators.torque_limit_Nm);
  }
  return out;
}

std::string plant_metrics_md(const std::vector<std::string>& labels,
                             const std::vector<const RunMetrics*>& runs) {
  std::string out;
  if (runs.empty()) return out;
  const PlantMetrics& first = runs.front()->plant;
  if (!first.pulses.empty()) {
    out += "| pulse | t (s) | torque (N m) |";
    for (const auto& l : labels) append(out, " %s peak (deg) | %s recovery (s) | %s IAE (deg s) |", l.c_str(), l.c_str(), l.c_str());
    out += "\n|---|---|---|";
    for (size_t i = 0; i < labels.size(); ++i) out += "---|---|---|";
    out += "\n";
    for (size_t k = 0; k < first.pulses.size(); ++k) {
      const PulseMetrics& p = first.pulses[k];
      append(out, "| %d | %g to %g | (%g, %g, %g) |", p.index, p.t_start_s, p.t_end_s, p.torque_Nm.x(),
             p.torque_Nm.y(), p.torque_Nm.z());
      for (const RunMetrics* r : runs) {
        if (k >= r->plant.pulses.size()) {
          out += " - | - | - |";
          continue;
        }
        const PulseMetrics& q = r->plant.pulses[k];
        append(out, " %s | %s | %s |", fmt(q.peak_deviation_deg).c_str(),
               q.recovery_s ? fmt(*q.recovery_s).c_str() : "not recovered", fmt(q.iae_deg_s).c_str());
      }
      out += "\n";
    }
    append(out, "\nRecovery: from the pulse's start until the geodesic error stays inside %.1f deg "
                "until the next pulse (or the run's end).\n", PlantMetrics::kRecoveryBand_deg);
  }
  if (first.thrusters) {
    if (!out.empty()) out += "\n";
    out += "Share of time at a thrust limit:";
    for (size_t i = 0; i < runs.size(); ++i) {
      const PlantMetrics& m = runs[i]->plant;
      append(out, "%s %s: any %.1f %% (", i ? ";" : "", labels[i].c_str(), 100.0 * m.any_thruster_limit_share);
      for (size_t k = 0; k < m.thruster_limit_share.size(); ++k)
        append(out, "%sf%zu %.1f", k ? ", " : "", k + 1, 100.0 * m.thruster_limit_share[k]);
      out += ")";
    }
    out += "\n";
  }
  return out;
}

}  // namespace auvtune::io
