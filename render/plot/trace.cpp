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

TraceDecimator::TraceDecimator(std::size_t whole_samples, std::size_t max_buckets)
    : whole_samples_(whole_samples), max_buckets_(max_buckets) {
  // Two at least, so that merging neighbours always frees a bucket.
  if (max_buckets < 2) throw std::invalid_argument("TraceDecimator: max_buckets must be >= 2");
}

void TraceDecimator::reserve(std::size_t expected_samples) {
  if (!decimated()) rows_.reserve(std::min(expected_samples, whole_samples_));
}

void TraceDecimator::add(const engine::ControlSample& s) {
  add(s.t_s, s.euler_rad, s.euler_d_rad, s.x.w_B_radps, s.tau_B_Nm);
}

void TraceDecimator::add(double t_s, const Eigen::Vector3d& euler_rad,
                         const Eigen::Vector3d& euler_d_rad, const Eigen::Vector3d& w_B_radps,
                         const Eigen::Vector3d& tau_B_Nm) {
  Row r{t_s, {}};
  for (int a = 0; a < 3; ++a) {
    r.v[a] = euler_rad[a];
    r.v[3 + a] = euler_d_rad[a];
    r.v[6 + a] = w_B_radps[a];
    r.v[9 + a] = tau_B_Nm[a];
  }
  const std::uint64_t index = samples_++;
  if (!decimated()) {
    if (rows_.size() < whole_samples_) {
      rows_.push_back(r);
      return;
    }
    start_buckets();
  }
  add_row(index, r);
}

std::size_t TraceDecimator::bucket_samples() const {
  return decimated() ? std::size_t{1} << level_ : 1;
}

std::size_t TraceDecimator::points() const {
  if (!decimated()) return rows_.size();
  std::size_t n = 0;
  for (const Bucket& b : buckets_) n += b.n > 2 ? 4 : b.n;  // as trace() gives them
  return n;
}

std::size_t TraceDecimator::max_points() const {
  return std::max(whole_samples_, 4 * max_buckets_);
}

// The rows kept so far (samples 0 .. n-1) become buckets of 2^level samples, the level the
// smallest at which they and the sample being added fit in max_buckets_.
void TraceDecimator::start_buckets() {
  const std::uint64_t n = rows_.size() + 1;
  level_ = 0;
  while (((n - 1) >> level_) + 1 > max_buckets_) ++level_;
  buckets_.reserve(max_buckets_);
  std::vector<Row> rows;
  rows.swap(rows_);  // freed on return
  for (std::size_t i = 0; i < rows.size(); ++i) add_row(i, rows[i]);
}

void TraceDecimator::add_row(std::uint64_t index, const Row& r) {
  std::uint64_t b = index >> level_;
  if (b >= buckets_.size() && buckets_.size() == max_buckets_) {
    merge_pairs();
    b = index >> level_;
  }
  if (b < buckets_.size()) {
    Bucket& k = buckets_.back();
    ++k.n;
    k.t_last = r.t_s;
    k.last = r.v;
    for (int c = 0; c < kChannels; ++c) {
      const double v = r.v[c];
      if (std::isnan(k.lo[c])) continue;  // a gap already
      if (!std::isfinite(v)) {
        k.lo[c] = k.hi[c] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      // Strict: of equal values the earlier is kept, as decimate_columns does.
      if (v < k.lo[c]) k.lo[c] = v, k.lo_at[c] = index;
      if (v > k.hi[c]) k.hi[c] = v, k.hi_at[c] = index;
    }
    return;
  }
  Bucket k;
  k.n = 1;
  k.t_first = k.t_last = r.t_s;
  k.first = k.last = k.lo = k.hi = r.v;
  for (int c = 0; c < kChannels; ++c) {
    if (!std::isfinite(r.v[c])) k.lo[c] = k.hi[c] = std::numeric_limits<double>::quiet_NaN();
    k.lo_at[c] = k.hi_at[c] = index;
  }
  buckets_.push_back(k);
}

// Buckets 2j and 2j+1 become bucket j, of twice the samples; an odd last one stays as it is
// (half full at the new level, it goes on taking samples).
void TraceDecimator::merge_pairs() {
  const std::size_t n = buckets_.size();
  for (std::size_t j = 0; 2 * j + 1 < n; ++j) {
    const Bucket a = buckets_[2 * j];
    const Bucket& b = buckets_[2 * j + 1];
    Bucket& m = buckets_[j];
    m = a;
    m.n = a.n + b.n;
    m.t_last = b.t_last;
    m.last = b.last;
    for (int c = 0; c < kChannels; ++c) {
      if (std::isnan(a.lo[c]) || std::isnan(b.lo[c])) {
        m.lo[c] = m.hi[c] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      if (b.lo[c] < a.lo[c]) m.lo[c] = b.lo[c], m.lo_at[c] = b.lo_at[c];
      if (b.hi[c] > a.hi[c]) m.hi[c] = b.hi[c], m.hi_at[c] = b.hi_at[c];
    }
  }
  if (n % 2 == 1) buckets_[n / 2] = buckets_[n - 1];
  buckets_.resize((n + 1) / 2);
  ++level_;
}

RunTrace TraceDecimator::trace(std::string label, double torque_limit_Nm) const {
  RunTrace tr;
  tr.label = std::move(label);
  tr.torque_limit_Nm = torque_limit_Nm;
  const std::size_t n = points();
  tr.t_s.reserve(n);
  tr.euler_rad.reserve(n);
  tr.euler_d_rad.reserve(n);
  tr.w_B_radps.reserve(n);
  tr.tau_B_Nm.reserve(n);
  const auto push = [&](double t, const Values& v) {
    tr.t_s.push_back(t);
    tr.euler_rad.emplace_back(v[0], v[1], v[2]);
    tr.euler_d_rad.emplace_back(v[3], v[4], v[5]);
    tr.w_B_radps.emplace_back(v[6], v[7], v[8]);
    tr.tau_B_Nm.emplace_back(v[9], v[10], v[11]);
  };
  if (!decimated()) {
    for (const Row& r : rows_) push(r.t_s, r.v);
    return tr;
  }
  for (const Bucket& b : buckets_) {
    push(b.t_first, b.first);
    if (b.n > 2) {
      Values early, late;  // per channel, the extreme that came first, then the other
      for (int c = 0; c < kChannels; ++c) {
        const bool lo_first = b.lo_at[c] <= b.hi_at[c];
        early[c] = lo_first ? b.lo[c] : b.hi[c];
        late[c] = lo_first ? b.hi[c] : b.lo[c];
      }
      const double span = b.t_last - b.t_first;
      push(b.t_first + span / 3.0, early);
      push(b.t_first + 2.0 * span / 3.0, late);
    }
    if (b.n > 1) push(b.t_last, b.last);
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
