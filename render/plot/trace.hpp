// One run's time series as the figures take it: SI inside, degrees only when drawn.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "simulation.hpp"

namespace auvtune::render {

struct RunTrace {
  std::string label;                         // legend name, e.g. "PID", "adaptive"
  std::vector<double> t_s;                   // sample times, non-decreasing
  std::vector<Eigen::Vector3d> euler_rad;    // actual (roll, pitch, yaw), ZYX
  std::vector<Eigen::Vector3d> euler_d_rad;  // desired (roll, pitch, yaw) of R_d(t)
  std::vector<Eigen::Vector3d> w_B_radps;    // body rates (p, q, r)
  std::vector<Eigen::Vector3d> tau_B_Nm;     // saturated control moments
  double torque_limit_Nm = 50.0;             // the saturation drawn as +-lines, > 0
};

// The control samples of a run (engine::run_config's callback) as a trace.
RunTrace trace_from_samples(std::string label, const std::vector<engine::ControlSample>& samples,
                            double torque_limit_Nm = 50.0);

// A RunTrace built sample by sample in bounded memory, for a run of any length (scenario.duration
// goes to 1e5 s: 1e8 samples at 1 kHz, where keeping them all would take gigabytes).
//
// Up to `whole_samples` samples it keeps every one, so the trace of a run that fits (the paper's
// 50 s at 1 kHz is 50,000 samples) is exactly trace_from_samples's. Past that it keeps buckets of
// 2^k consecutive samples, k the smallest that needs at most `max_buckets` of them (when one more
// would be needed, neighbours merge in pairs: between max_buckets / 2 and max_buckets buckets
// cover the run). A bucket keeps its first and last sample and, for each of the 12 channels
// (euler, euler_d, w, tau, 3 each), its lowest and highest value and which came first; it gives
// the trace four points: the first sample, the two extremes in the order they came (at one and
// two thirds of the bucket's time span), the last sample. The figures keep per pixel column the
// first, lowest, highest and last point (decimate_columns), so with 3.4 or more buckets per
// column of a 1200 px figure every peak and one-sample spike is drawn at its height, within a
// bucket of its time. The points' times depend only on the sample times, not on the values:
// two runs of one schedule get the same t_s and euler_d_rad, so Fig. 5 still draws the setpoint
// once. A non-finite value makes both extremes of its channel NaN in that bucket: a gap, as the
// figures draw one for a non-finite sample.
class TraceDecimator {
 public:
  static constexpr std::size_t kWholeSamples = 65536;  // 65.5 s at 1 kHz, 6.8 MB
  static constexpr std::size_t kMaxBuckets = 8192;     // 32,768 points, 5 MB of buckets

  explicit TraceDecimator(std::size_t whole_samples = kWholeSamples,
                          std::size_t max_buckets = kMaxBuckets);

  // Room for the samples a run is expected to take (never more than whole_samples).
  void reserve(std::size_t expected_samples);
  void add(const engine::ControlSample& s);
  // Times non-decreasing, as validate_trace wants them.
  void add(double t_s, const Eigen::Vector3d& euler_rad, const Eigen::Vector3d& euler_d_rad,
           const Eigen::Vector3d& w_B_radps, const Eigen::Vector3d& tau_B_Nm);

  std::size_t samples() const { return samples_; }  // added so far
  bool decimated() const { return level_ >= 0; }    // past whole_samples
  std::size_t bucket_samples() const;               // samples per bucket, 1 while whole
  std::size_t points() const;                       // the length of trace()'s series
  // The most points() can ever be: max(whole_samples, 4 * max_buckets), whatever the run.
  std::size_t max_points() const;

  RunTrace trace(std::string label, double torque_limit_Nm = 50.0) const;

 private:
  static constexpr int kChannels = 12;
  using Values = std::array<double, kChannels>;
  struct Row {
    double t_s;
    Values v;
  };
  struct Bucket {
    double t_first, t_last;
    Values first, last, lo, hi;
    std::array<std::uint64_t, kChannels> lo_at, hi_at;  // sample index of each extreme
    std::uint64_t n;                                     // samples in the bucket
  };

  void add_row(std::uint64_t index, const Row& r);
  void start_buckets();
  void merge_pairs();

  std::size_t whole_samples_, max_buckets_;
  std::size_t samples_ = 0;
  int level_ = -1;         // buckets of 2^level_ samples; -1: every sample kept in rows_
  std::vector<Row> rows_;  // while whole
  std::vector<Bucket> buckets_;
};

// Throws std::invalid_argument naming the trace and the field: a series whose length differs
// from t_s, an empty t_s, times that go backwards, a torque limit that is not positive and
// finite. Non-finite samples are accepted: the figures leave a gap there.
void validate_trace(const RunTrace& trace);

}  // namespace auvtune::render
