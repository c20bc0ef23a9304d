#include "metrics_tables.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <optional>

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

}  // namespace auvtune::io
