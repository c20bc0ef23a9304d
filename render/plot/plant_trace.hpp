// One run's series of the plant beyond the paper (PLANT.md; issue 12) as the plant figures take
// them: the thrust per thruster with its range and the torque demanded of the actuators against
// the torque they produce (thrusters on), the measured attitude's error (sensors on). SI inside,
// degrees only when drawn.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "plot/trace.hpp"
#include "simulation.hpp"

namespace auvtune::render {

struct PlantTrace {
  std::string label;        // legend name, e.g. "PID", "adaptive"
  std::vector<double> t_s;  // sample times, non-decreasing
  // Thrusters (every series empty without them): F_k per thruster (N), thrust_N[i][k], and its
  // range [thrust_min_N[i], thrust_max_N[i]]; the torque asked of the thrusters (the attitude
  // controller's, before any clipping) and the torque B F_k they produce.
  std::vector<std::vector<double>> thrust_N;
  std::vector<double> thrust_min_N, thrust_max_N;
  std::vector<Eigen::Vector3d> tau_demanded_B_Nm, tau_achieved_B_Nm;
  // Sensors (empty without them): measured minus true (roll, pitch, yaw), each wrapped to
  // [-pi, pi): the AHRS noise and what the delay adds.
  std::vector<Eigen::Vector3d> euler_error_measured_rad;

  bool thrusters() const { return !thrust_N.empty(); }
  bool sensors() const { return !euler_error_measured_rad.empty(); }
};

// Throws std::invalid_argument naming the trace and the field: an empty t_s, a series whose
// length differs from t_s, limits that are not one finite min < max per thruster, times that go
// backwards, a trace with neither thrusters nor sensors.
void validate_plant_trace(const PlantTrace& trace);

// A PlantTrace built sample by sample in bounded memory (SeriesDecimator, on the same sample
// times as the run's TraceDecimator, so its points fall where Figs. 5-7's do): n + 6 channels
// with n thrusters, 3 with sensors. A plant with neither keeps nothing (active() false).
class PlantTraceDecimator {
 public:
  explicit PlantTraceDecimator(const engine::PlantConfig& plant,
                               std::size_t whole_samples = SeriesDecimator::kWholeSamples,
                               std::size_t max_buckets = SeriesDecimator::kMaxBuckets);
  bool active() const { return d_.has_value(); }
  std::size_t channels() const { return d_ ? d_->channels() : 0; }
  void reserve(std::size_t expected_samples);
  void add(const engine::ControlSample& s);  // nothing when not active
  const SeriesDecimator* decimator() const { return d_ ? &*d_ : nullptr; }
  // Empty (no t_s) when not active.
  PlantTrace trace(std::string label) const;

 private:
  int thrusters_ = 0;
  bool sensors_ = false;
  std::vector<double> min_N_, max_N_;
  std::vector<double> row_;
  std::optional<SeriesDecimator> d_;
};

}  // namespace auvtune::render
