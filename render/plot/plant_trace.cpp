#include "plot/plant_trace.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "so3.hpp"

namespace auvtune::render {
namespace {

// To [-pi, pi): the difference of two Euler angles, so that a yaw of 179.9 deg measured as
// -179.9 deg is an error of 0.2 deg, not 359.8.
double wrap_pi(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  if (!std::isfinite(a)) return a;
  return a - kTwoPi * std::floor((a + std::numbers::pi) / kTwoPi);
}

}  // namespace

void validate_plant_trace(const PlantTrace& tr) {
  const std::string who = "PlantTrace \"" + tr.label + "\": ";
  if (tr.t_s.empty()) throw std::invalid_argument(who + "t_s is empty");
  if (!tr.thrusters() && !tr.sensors())
    throw std::invalid_argument(who + "neither thrust nor measured attitude (nothing to plot)");
  const auto check = [&](std::size_t n, const std::string& name) {
    if (n != tr.t_s.size())
      throw std::invalid_argument(who + name + " has " + std::to_string(n) +
                                  " samples but t_s has " + std::to_string(tr.t_s.size()));
  };
  for (std::size_t i = 0; i < tr.thrust_N.size(); ++i)
    check(tr.thrust_N[i].size(), "thrust_N[" + std::to_string(i) + "]");
  if (tr.thrusters()) {
    check(tr.tau_demanded_B_Nm.size(), "tau_demanded_B_Nm");
    check(tr.tau_achieved_B_Nm.size(), "tau_achieved_B_Nm");
    if (tr.thrust_min_N.size() != tr.thrust_N.size() ||
        tr.thrust_max_N.size() != tr.thrust_N.size())
      throw std::invalid_argument(who +
                                  "thrust_min_N and thrust_max_N need one value per thruster (" +
                                  std::to_string(tr.thrust_N.size()) + ")");
    for (std::size_t i = 0; i < tr.thrust_N.size(); ++i)
      if (!(std::isfinite(tr.thrust_min_N[i]) && std::isfinite(tr.thrust_max_N[i]) &&
            tr.thrust_min_N[i] < tr.thrust_max_N[i]))
        throw std::invalid_argument(who + "thruster " + std::to_string(i + 1) +
                                    ": its range must be finite with min < max");
  }
  if (tr.sensors()) check(tr.euler_error_measured_rad.size(), "euler_error_measured_rad");
  check_times_increase(tr.t_s, who);
}

PlantTraceDecimator::PlantTraceDecimator(const engine::PlantConfig& plant,
                                         std::size_t whole_samples, std::size_t max_buckets) {
  if (plant.thrusters()) {
    thrusters_ = static_cast<int>(plant.actuators.thrusters.size());
    for (const auto& t : plant.actuators.thrusters) {
      min_N_.push_back(t.min_N);
      max_N_.push_back(t.max_N);
    }
  }
  sensors_ = plant.sensors.enabled;
  const std::size_t channels = (thrusters_ > 0 ? thrusters_ + 6 : 0) + (sensors_ ? 3 : 0);
  if (channels > 0) {
    d_.emplace(channels, whole_samples, max_buckets);
    row_.resize(channels);
  }
}

void PlantTraceDecimator::reserve(std::size_t expected_samples) {
  if (d_) d_->reserve(expected_samples);
}

void PlantTraceDecimator::add(const engine::ControlSample& s) {
  if (!d_) return;
  std::size_t c = 0;
  if (thrusters_ > 0) {
    for (int i = 0; i < thrusters_; ++i) row_[c++] = s.plant.thrust_N[static_cast<std::size_t>(i)];
    for (int a = 0; a < 3; ++a) row_[c++] = s.plant.tau_demanded_B_Nm[a];
    for (int a = 0; a < 3; ++a) row_[c++] = s.plant.tau_achieved_B_Nm[a];
  }
  if (sensors_) {
    const Eigen::Vector3d measured = engine::euler_zyx_from_quat(s.plant.measured.q_NB);
    for (int a = 0; a < 3; ++a) row_[c++] = wrap_pi(measured[a] - s.euler_rad[a]);
  }
  d_->add(s.t_s, row_);
}

PlantTrace PlantTraceDecimator::trace(std::string label) const {
  PlantTrace tr;
  tr.label = std::move(label);
  if (!d_) return tr;
  SeriesDecimator::Series s = d_->series();
  const std::size_t n = s.t_s.size();
  const auto vec3 = [&](std::size_t c0) {
    std::vector<Eigen::Vector3d> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = {s.v[c0][i], s.v[c0 + 1][i], s.v[c0 + 2][i]};
    return out;
  };
  std::size_t c = 0;
  if (thrusters_ > 0) {
    for (int i = 0; i < thrusters_; ++i) tr.thrust_N.push_back(std::move(s.v[c++]));
    tr.thrust_min_N = min_N_;
    tr.thrust_max_N = max_N_;
    tr.tau_demanded_B_Nm = vec3(c);
    tr.tau_achieved_B_Nm = vec3(c + 3);
    c += 6;
  }
  if (sensors_) tr.euler_error_measured_rad = vec3(c);
  tr.t_s = std::move(s.t_s);
  return tr;
}

}  // namespace auvtune::render
