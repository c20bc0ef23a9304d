// One run's time series as the figures take it: SI inside, degrees only when drawn.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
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

// Series of `channels` values sampled at non-decreasing times, kept sample by sample in bounded
// memory for a run of any length (scenario.duration goes to 1e5 s: 1e8 samples at 1 kHz, where
// keeping them all would take gigabytes). TraceDecimator below is this for the 12 channels of
// Figs. 5-7; the plant's figures (thrust per thruster, demanded and achieved torque, measured
// attitude) use it with their own channels, so that their series share the paper figures' times.
//
// Up to `whole_samples` samples it keeps every one, so the series of a run that fits (the paper's
// 50 s at 1 kHz is 50,000 samples) are the samples themselves. Past that it keeps buckets of 2^k
// consecutive samples, k the smallest that needs at most `max_buckets` of them (when one more
// would be needed, neighbours merge in pairs: between max_buckets / 2 and max_buckets buckets
// cover the run). A bucket keeps its first and last sample and, for each channel, its lowest and
// highest value and which came first; it gives the series four points: the first sample, the two
// extremes in the order they came (at one and two thirds of the bucket's time span), the last
// sample. The figures keep per pixel column the first, lowest, highest and last point
// (decimate_columns), so with 3.4 or more buckets per column of a 1200 px figure every peak and
// one-sample spike is drawn at its height, within a bucket of its time. The points' times depend
// only on the sample times, not on the values: two runs of one schedule get the same times. A
// non-finite value makes both extremes of its channel NaN in that bucket: a gap, as the figures
// draw one for a non-finite sample.
//
// Memory: 8 (1 + channels) bytes per sample kept whole, 48 channels + 24 bytes per bucket kept
// after that: with 12 channels 6.8 MB, then 4.9 MB.
class SeriesDecimator {
 public:
  static constexpr std::size_t kWholeSamples = 65536;  // 65.5 s at 1 kHz
  static constexpr std::size_t kMaxBuckets = 8192;     // 32,768 points

  explicit SeriesDecimator(std::size_t channels, std::size_t whole_samples = kWholeSamples,
                           std::size_t max_buckets = kMaxBuckets);

  std::size_t channels() const { return channels_; }
  // Room for the samples a run is expected to take (never more than whole_samples).
  void reserve(std::size_t expected_samples);
  // `v` holds channels() values; times non-decreasing, as validate_trace wants them.
  void add(double t_s, std::span<const double> v);

  std::size_t samples() const { return samples_; }  // added so far
  bool decimated() const { return level_ >= 0; }    // past whole_samples
  std::size_t bucket_samples() const;               // samples per bucket, 1 while whole
  std::size_t points() const;                       // the length of series()'s t_s
  // The most points() can ever be: max(whole_samples, 4 * max_buckets), whatever the run.
  std::size_t max_points() const;

  struct Series {
    std::vector<double> t_s;
    std::vector<std::vector<double>> v;  // v[channel][point]
  };
  Series series() const;

 private:
  struct Head {
    double t_first, t_last;
    std::uint64_t n;  // samples in the bucket
  };
  // A bucket's values: first, last, lo, hi (channels_ each), and the sample index of lo and hi.
  double* first(std::size_t b) { return &vals_[4 * channels_ * b]; }
  double* last(std::size_t b) { return first(b) + channels_; }
  double* lo(std::size_t b) { return first(b) + 2 * channels_; }
  double* hi(std::size_t b) { return first(b) + 3 * channels_; }
  std::uint64_t* lo_at(std::size_t b) { return &at_[2 * channels_ * b]; }
  std::uint64_t* hi_at(std::size_t b) { return lo_at(b) + channels_; }

  void add_row(std::uint64_t index, double t_s, const double* v);
  void start_buckets();
  void merge_pairs();
  void copy_bucket(std::size_t from, std::size_t to);

  std::size_t channels_, whole_samples_, max_buckets_;
  std::size_t samples_ = 0;
  int level_ = -1;            // buckets of 2^level_ samples; -1: every sample kept in rows_
  std::vector<double> rows_;  // while whole: t, then the channels, per sample
  std::vector<Head> heads_;
  std::vector<double> vals_;
  std::vector<std::uint64_t> at_;
};

// A RunTrace built sample by sample in bounded memory: SeriesDecimator for the 12 channels
// (euler, euler_d, w, tau, 3 each) of Figs. 5-7. Up to `whole_samples` samples the trace is
// exactly trace_from_samples's; past that its points are the buckets' (SeriesDecimator), so two
// runs of one schedule get the same t_s and euler_d_rad, and Fig. 5 still draws the setpoint once.
class TraceDecimator {
 public:
  static constexpr std::size_t kWholeSamples = SeriesDecimator::kWholeSamples;  // 6.8 MB
  static constexpr std::size_t kMaxBuckets = SeriesDecimator::kMaxBuckets;      // 5 MB of buckets

  explicit TraceDecimator(std::size_t whole_samples = kWholeSamples,
                          std::size_t max_buckets = kMaxBuckets);

  // Room for the samples a run is expected to take (never more than whole_samples).
  void reserve(std::size_t expected_samples) { d_.reserve(expected_samples); }
  void add(const engine::ControlSample& s);
  // Times non-decreasing, as validate_trace wants them.
  void add(double t_s, const Eigen::Vector3d& euler_rad, const Eigen::Vector3d& euler_d_rad,
           const Eigen::Vector3d& w_B_radps, const Eigen::Vector3d& tau_B_Nm);

  std::size_t samples() const { return d_.samples(); }
  bool decimated() const { return d_.decimated(); }
  std::size_t bucket_samples() const { return d_.bucket_samples(); }
  std::size_t points() const { return d_.points(); }
  std::size_t max_points() const { return d_.max_points(); }

  RunTrace trace(std::string label, double torque_limit_Nm = 50.0) const;

 private:
  SeriesDecimator d_;
};

// Throws std::invalid_argument naming the trace and the field: a series whose length differs
// from t_s, an empty t_s, times that go backwards, a torque limit that is not positive and
// finite. Non-finite samples are accepted: the figures leave a gap there.
void validate_trace(const RunTrace& trace);
// Throws std::invalid_argument (prefixed with `who`) where a finite time is below an earlier one.
void check_times_increase(const std::vector<double>& t_s, const std::string& who);

}  // namespace auvtune::render
