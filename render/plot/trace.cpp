#include "plot/trace.hpp"

#include <cmath>
#include <stdexcept>

namespace auvtune::render {

RunTrace trace_from_samples(std::string label, const std::vector<engine::ControlSample>& samples,
                            double torque_limit_Nm) {
  RunTrace tr;
  tr.label = std::move(label);
  tr.torque_limit_Nm = torque_limit_Nm;
  const std::size_t n = samples.size();
  tr.t_s.reserve(n);
  tr.euler_rad.reserve(n);
  tr.euler_d_rad.reserve(n);
  tr.w_B_radps.reserve(n);
  tr.tau_B_Nm.reserve(n);
  for (const auto& s : samples) {
    tr.t_s.push_back(s.t_s);
    tr.euler_rad.push_back(s.euler_rad);
    tr.euler_d_rad.push_back(s.euler_d_rad);
    tr.w_B_radps.push_back(s.x.w_B_radps);
    tr.tau_B_Nm.push_back(s.tau_B_Nm);
  }
  return tr;
}

void validate_trace(const RunTrace& tr) {
  const std::string who = "RunTrace \"" + tr.label + "\": ";
  if (tr.t_s.empty()) throw std::invalid_argument(who + "t_s is empty");
  const auto check = [&](const std::vector<Eigen::Vector3d>& v, const char* name) {
    if (v.size() != tr.t_s.size())
      throw std::invalid_argument(who + name + " has " + std::to_string(v.size()) +
                                  " samples but t_s has " + std::to_string(tr.t_s.size()));
  };
  check(tr.euler_rad, "euler_rad");
  check(tr.euler_d_rad, "euler_d_rad");
  check(tr.w_B_radps, "w_B_radps");
  check(tr.tau_B_Nm, "tau_B_Nm");
  // The per-column decimation walks the samples in order; times out of order would scatter a
  // curve across columns. NaN times are gaps and do not count.
  double last = -INFINITY;
  for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
    if (!std::isfinite(tr.t_s[i])) continue;
    if (tr.t_s[i] < last)
      throw std::invalid_argument(who + "t_s decreases at index " + std::to_string(i));
    last = tr.t_s[i];
  }
  if (!(tr.torque_limit_Nm > 0.0 && std::isfinite(tr.torque_limit_Nm)))
    throw std::invalid_argument(who + "torque_limit_Nm must be positive and finite, got " +
                                std::to_string(tr.torque_limit_Nm));
}

}  // namespace auvtune::render
