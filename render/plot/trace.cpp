#include "plot/trace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

SeriesDecimator::SeriesDecimator(std::size_t channels, std::size_t whole_samples,
                                 std::size_t max_buckets)
    : channels_(channels), whole_samples_(whole_samples), max_buckets_(max_buckets) {
  // Two at least, so that merging neighbours always frees a bucket.
  if (max_buckets < 2) throw std::invalid_argument("TraceDecimator: max_buckets must be >= 2");
  if (channels == 0) throw std::invalid_argument("SeriesDecimator: no channels");
}

void SeriesDecimator::reserve(std::size_t expected_samples) {
  if (!decimated()) rows_.reserve(std::min(expected_samples, whole_samples_) * (1 + channels_));
}

void SeriesDecimator::add(double t_s, std::span<const double> v) {
  if (v.size() != channels_)
    throw std::invalid_argument("SeriesDecimator: " + std::to_string(v.size()) + " values for " +
                                std::to_string(channels_) + " channels");
  const std::uint64_t index = samples_++;
  if (!decimated()) {
    if (rows_.size() < whole_samples_ * (1 + channels_)) {
      rows_.push_back(t_s);
      rows_.insert(rows_.end(), v.begin(), v.end());
      return;
    }
    start_buckets();
  }
  add_row(index, t_s, v.data());
}

std::size_t SeriesDecimator::bucket_samples() const {
  return decimated() ? std::size_t{1} << level_ : 1;
}

std::size_t SeriesDecimator::points() const {
  if (!decimated()) return rows_.size() / (1 + channels_);
  std::size_t n = 0;
  for (const Head& h : heads_) n += h.n > 2 ? 4 : h.n;  // as series() gives them
  return n;
}

std::size_t SeriesDecimator::max_points() const {
  return std::max(whole_samples_, 4 * max_buckets_);
}

// The rows kept so far (samples 0 .. n-1) become buckets of 2^level samples, the level the
// smallest at which they and the sample being added fit in max_buckets_.
void SeriesDecimator::start_buckets() {
  const std::size_t stride = 1 + channels_;
  const std::uint64_t n = rows_.size() / stride + 1;
  level_ = 0;
  while (((n - 1) >> level_) + 1 > max_buckets_) ++level_;
  heads_.reserve(max_buckets_);
  vals_.reserve(max_buckets_ * 4 * channels_);
  at_.reserve(max_buckets_ * 2 * channels_);
  std::vector<double> rows;
  rows.swap(rows_);  // freed on return
  for (std::size_t i = 0; i * stride < rows.size(); ++i)
    add_row(i, rows[i * stride], &rows[i * stride + 1]);
}

void SeriesDecimator::add_row(std::uint64_t index, double t_s, const double* v) {
  std::uint64_t b = index >> level_;
  if (b >= heads_.size() && heads_.size() == max_buckets_) {
    merge_pairs();
    b = index >> level_;
  }
  const std::size_t C = channels_;
  if (b < heads_.size()) {
    const std::size_t k = heads_.size() - 1;
    Head& h = heads_[k];
    ++h.n;
    h.t_last = t_s;
    std::copy(v, v + C, last(k));
    double *l = lo(k), *u = hi(k);
    std::uint64_t *la = lo_at(k), *ua = hi_at(k);
    for (std::size_t c = 0; c < C; ++c) {
      if (std::isnan(l[c])) continue;  // a gap already
      if (!std::isfinite(v[c])) {
        l[c] = u[c] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      // Strict: of equal values the earlier is kept, as decimate_columns does.
      if (v[c] < l[c]) l[c] = v[c], la[c] = index;
      if (v[c] > u[c]) u[c] = v[c], ua[c] = index;
    }
    return;
  }
  const std::size_t k = heads_.size();
  heads_.push_back({t_s, t_s, 1});
  vals_.resize(vals_.size() + 4 * C);
  at_.resize(at_.size() + 2 * C);
  for (double* dst : {first(k), last(k), lo(k), hi(k)}) std::copy(v, v + C, dst);
  for (std::size_t c = 0; c < C; ++c) {
    if (!std::isfinite(v[c])) lo(k)[c] = hi(k)[c] = std::numeric_limits<double>::quiet_NaN();
    lo_at(k)[c] = hi_at(k)[c] = index;
  }
}

void SeriesDecimator::copy_bucket(std::size_t from, std::size_t to) {
  if (from == to) return;
  heads_[to] = heads_[from];
  std::copy(first(from), first(from) + 4 * channels_, first(to));
  std::copy(lo_at(from), lo_at(from) + 2 * channels_, lo_at(to));
}

// Buckets 2j and 2j+1 become bucket j, of twice the samples; an odd last one stays as it is
// (half full at the new level, it goes on taking samples).
void SeriesDecimator::merge_pairs() {
  const std::size_t n = heads_.size(), C = channels_;
  for (std::size_t j = 0; 2 * j + 1 < n; ++j) {
    copy_bucket(2 * j, j);  // j < 2j + 1: bucket 2j + 1 is still whole
    const std::size_t b = 2 * j + 1;
    heads_[j].n += heads_[b].n;
    heads_[j].t_last = heads_[b].t_last;
    std::copy(last(b), last(b) + C, last(j));
    for (std::size_t c = 0; c < C; ++c) {
      if (std::isnan(lo(j)[c]) || std::isnan(lo(b)[c])) {
        lo(j)[c] = hi(j)[c] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      if (lo(b)[c] < lo(j)[c]) lo(j)[c] = lo(b)[c], lo_at(j)[c] = lo_at(b)[c];
      if (hi(b)[c] > hi(j)[c]) hi(j)[c] = hi(b)[c], hi_at(j)[c] = hi_at(b)[c];
    }
  }
  if (n % 2 == 1) copy_bucket(n - 1, n / 2);
  const std::size_t m = (n + 1) / 2;
  heads_.resize(m);
  vals_.resize(m * 4 * C);
  at_.resize(m * 2 * C);
  ++level_;
}

SeriesDecimator::Series SeriesDecimator::series() const {
  Series s;
  const std::size_t n = points(), C = channels_;
  s.t_s.reserve(n);
  s.v.assign(C, {});
  for (auto& v : s.v) v.reserve(n);
  const auto push = [&](double t, const double* v) {
    s.t_s.push_back(t);
    for (std::size_t c = 0; c < C; ++c) s.v[c].push_back(v[c]);
  };
  if (!decimated()) {
    for (std::size_t i = 0; i < rows_.size(); i += 1 + C) push(rows_[i], &rows_[i + 1]);
    return s;
  }
  std::vector<double> early(C), late(C);
  for (std::size_t k = 0; k < heads_.size(); ++k) {
    const Head& h = heads_[k];
    const double* base = &vals_[4 * C * k];
    const double *f = base, *l = base + C, *lo_v = base + 2 * C, *hi_v = base + 3 * C;
    const std::uint64_t *la = &at_[2 * C * k], *ha = la + C;
    push(h.t_first, f);
    if (h.n > 2) {
      // Per channel, the extreme that came first, then the other.
      for (std::size_t c = 0; c < C; ++c) {
        const bool lo_first = la[c] <= ha[c];
        early[c] = lo_first ? lo_v[c] : hi_v[c];
        late[c] = lo_first ? hi_v[c] : lo_v[c];
      }
      const double span = h.t_last - h.t_first;
      push(h.t_first + span / 3.0, early.data());
      push(h.t_first + 2.0 * span / 3.0, late.data());
    }
    if (h.n > 1) push(h.t_last, l);
  }
  return s;
}

TraceDecimator::TraceDecimator(std::size_t whole_samples, std::size_t max_buckets)
    : d_(12, whole_samples, max_buckets) {}

void TraceDecimator::add(const engine::ControlSample& s) {
  add(s.t_s, s.euler_rad, s.euler_d_rad, s.x.w_B_radps, s.tau_B_Nm);
}

void TraceDecimator::add(double t_s, const Eigen::Vector3d& euler_rad,
                         const Eigen::Vector3d& euler_d_rad, const Eigen::Vector3d& w_B_radps,
                         const Eigen::Vector3d& tau_B_Nm) {
  std::array<double, 12> v;
  for (int a = 0; a < 3; ++a) {
    v[a] = euler_rad[a];
    v[3 + a] = euler_d_rad[a];
    v[6 + a] = w_B_radps[a];
    v[9 + a] = tau_B_Nm[a];
  }
  d_.add(t_s, v);
}

RunTrace TraceDecimator::trace(std::string label, double torque_limit_Nm) const {
  RunTrace tr;
  tr.label = std::move(label);
  tr.torque_limit_Nm = torque_limit_Nm;
  SeriesDecimator::Series s = d_.series();
  const std::size_t n = s.t_s.size();
  const auto vec3 = [&](int c0) {
    std::vector<Eigen::Vector3d> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = {s.v[c0][i], s.v[c0 + 1][i], s.v[c0 + 2][i]};
    return out;
  };
  tr.euler_rad = vec3(0);
  tr.euler_d_rad = vec3(3);
  tr.w_B_radps = vec3(6);
  tr.tau_B_Nm = vec3(9);
  tr.t_s = std::move(s.t_s);
  return tr;
}

void check_times_increase(const std::vector<double>& t_s, const std::string& who) {
  double last = -INFINITY;
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (!std::isfinite(t_s[i])) continue;  // NaN times are gaps and do not count
    if (t_s[i] < last)
      throw std::invalid_argument(who + "t_s decreases at index " + std::to_string(i));
    last = t_s[i];
  }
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
  check_times_increase(tr.t_s, who);
  if (!(tr.torque_limit_Nm > 0.0 && std::isfinite(tr.torque_limit_Nm)))
    throw std::invalid_argument(who + "torque_limit_Nm must be positive and finite, got " +
                                std::to_string(tr.torque_limit_Nm));
}

}  // namespace auvtune::render
