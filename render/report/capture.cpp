#include "capture.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "io/results_json.hpp"

namespace auvtune::render {
namespace {

// Samples are matched to a wanted time with this slack, as frame_at always has.
constexpr double kSlack_s = 1e-9;

// At most `max` points of `pts` (positions of samples 0, s, 2s, ... (m-1)s), evenly thinned, then
// `current` if the last point taken is not it already: a polyline from the start to the vehicle.
// With every sample kept (s = 1) this is the trail frame_at always drew.
std::vector<Eigen::Vector3d> thin(const std::vector<Eigen::Vector3d>& pts, bool current_is_last,
                                  const Eigen::Vector3d& current, std::size_t max) {
  std::vector<Eigen::Vector3d> out;
  const std::size_t m = pts.size();
  const std::size_t stride = std::max<std::size_t>(1, (m + max - 1) / std::max<std::size_t>(1, max));
  out.reserve(m / stride + 2);
  for (std::size_t i = 0; i < m; i += stride) out.push_back(pts[i]);
  if (out.empty() || (m - 1) % stride != 0 || !current_is_last) out.push_back(current);
  return out;
}

// Positions of samples 0, stride, 2 stride, ...: every sample up to kCapacity of them, then every
// other one of those each time it fills (1.5 MB at most).
class Trail {
 public:
  static constexpr std::size_t kCapacity = 65536;

  void add(std::uint64_t index, const Eigen::Vector3d& p) {
    if (index % stride_ != 0) return;
    if (pts_.size() == kCapacity) {
      for (std::size_t i = 0; 2 * i < pts_.size(); ++i) pts_[i] = pts_[2 * i];
      pts_.resize((pts_.size() + 1) / 2);
      stride_ *= 2;
      if (index % stride_ != 0) return;
    }
    pts_.push_back(p);
  }
  // The trail up to sample `index` (just added), at position p.
  std::vector<Eigen::Vector3d> up_to(std::uint64_t index, const Eigen::Vector3d& p,
                                     std::size_t max) const {
    const bool kept = index % stride_ == 0;
    return thin(pts_, kept && (pts_.size() - 1) * stride_ == index, p, max);
  }

 private:
  std::vector<Eigen::Vector3d> pts_;
  std::uint64_t stride_ = 1;
};

// What a frame needs of the latest sample; kept so that times past the last sample get it.
struct Latest {
  std::uint64_t index = 0;
  engine::ControlSample sample;
  std::vector<Eigen::Vector3d> contacts_N_m;
};

SceneFrame frame_of(const Latest& l, const Trail& trail, std::size_t max_trail_points) {
  SceneFrame f;
  f.q_NB = l.sample.x.q_NB;
  f.p_N_m = l.sample.x.p_N_m;
  f.q_NB_desired = l.sample.setpoint.attitude.q_ND;
  f.t_s = l.sample.t_s;
  f.trail_N_m = trail.up_to(l.index, l.sample.x.p_N_m, max_trail_points);
  f.contacts_N_m = l.contacts_N_m;
  return f;
}

}  // namespace

std::string controller_label(engine::ControllerKind k) {
  return k == engine::ControllerKind::kPid ? "PID" : "adaptive";
}

std::vector<double> report_frame_times(const engine::Config& cfg, double delay_s) {
  std::vector<double> t;
  const auto& rows = cfg.scenario.schedule;
  for (std::size_t k = 1; k < rows.size(); ++k) t.push_back(rows[k].t_s + delay_s);
  return t;
}

CapturedRun capture_run(const engine::Config& cfg, const CaptureOptions& o) {
  CapturedRun out;
  out.label = controller_label(cfg.controller);
  out.cfg = cfg;

  std::vector<double> wanted = o.frame_times_s ? *o.frame_times_s : report_frame_times(cfg);
  wanted.erase(std::remove_if(wanted.begin(), wanted.end(), [](double t) { return !std::isfinite(t); }),
               wanted.end());
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  const std::size_t trail_points =
      wanted.empty() ? o.max_trail_points
                     : std::min(o.max_trail_points,
                                std::max<std::size_t>(16, CaptureOptions::kTrailBudget / wanted.size()));
  out.frames.reserve(wanted.size());

  TraceDecimator decimator;
  const std::size_t expected =
      static_cast<std::size_t>(cfg.scenario.duration_s / cfg.control_period_s()) + 2;
  decimator.reserve(expected);
  PlantTraceDecimator plant(cfg.plant);
  plant.reserve(expected);
  Trail trail;
  Latest latest;
  engine::Simulation sim(cfg);
  const auto t0 = std::chrono::steady_clock::now();
  const engine::RunResult r = engine::run_to_end(sim, [&](const engine::ControlSample& s) {
    const std::uint64_t index = static_cast<std::uint64_t>(out.samples++);
    if (index == 0) out.start_s = s.t_s;
    out.end_s = s.t_s;
    decimator.add(s);
    plant.add(s);
    trail.add(index, s.x.p_N_m);
    latest.index = index;
    latest.sample = s;
    latest.contacts_N_m.clear();
    if (s.contact) {
      ++out.contact_samples;
      const engine::ContactSet& cs = sim.contact_set();
      for (int i = 0; i < cs.count; ++i)
        if (cs.points[i].depth0_m > 0.0) latest.contacts_N_m.push_back(cs.points[i].p0_N_m);
      if (latest.contacts_N_m.empty()) latest.contacts_N_m.push_back(s.x.p_N_m);
    }
    while (out.frames.size() < wanted.size() && s.t_s >= wanted[out.frames.size()] - kSlack_s)
      out.frames.push_back({wanted[out.frames.size()], frame_of(latest, trail, trail_points)});
  });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Times past the last sample (the end of a whole run, or anything after a fault) get the last.
  if (out.samples > 0)
    while (out.frames.size() < wanted.size())
      out.frames.push_back({wanted[out.frames.size()], frame_of(latest, trail, trail_points)});
  out.trace = decimator.trace(out.label, cfg.controllers.torque_limit_Nm);
  if (plant.active() && out.samples > 0) out.plant_trace = plant.trace(out.label);
  out.metrics = r.metrics;
  out.engine_report = io::engine_report(r, wall_s, cfg);
  out.fault = r.fault;
  return out;
}

double run_start_s(const CapturedRun& r) { return r.start_s; }
double run_end_s(const CapturedRun& r) { return r.end_s; }

SceneFrame frame_at(const CapturedRun& r, double t_s, std::size_t max_trail_points) {
  if (r.samples == 0) throw std::out_of_range("the run has no samples");
  // Samples are taken before each control step, so the last is one period before the end: a run
  // that was not cut short covers [0, duration], its end pictured by the last sample.
  const double lo = run_start_s(r);
  const double hi = r.fault ? run_end_s(r) : std::max(run_end_s(r), r.cfg.scenario.duration_s);
  if (!std::isfinite(t_s) || t_s < lo - kSlack_s || t_s > hi + kSlack_s) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "--t %g is outside the run; valid: [%g, %g] s", t_s, lo, hi);
    throw std::out_of_range(buf);
  }
  const auto it = std::lower_bound(r.frames.begin(), r.frames.end(), t_s - kSlack_s,
                                   [](const CapturedFrame& f, double t) { return f.wanted_t_s < t; });
  if (it == r.frames.end() || it->wanted_t_s > t_s + kSlack_s) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "t = %.9g s was not captured: capture_run keeps the scene only at "
                  "CaptureOptions::frame_times_s (%zu times here)",
                  t_s, r.frames.size());
    throw std::logic_error(buf);
  }
  SceneFrame f = it->frame;
  if (f.trail_N_m.size() - 1 > max_trail_points) {
    // The kept trail ends at the vehicle; thinned again, it still does.
    const Eigen::Vector3d current = f.trail_N_m.back();
    f.trail_N_m.pop_back();
    f.trail_N_m = thin(f.trail_N_m, false, current, max_trail_points);
  }
  return f;
}

}  // namespace auvtune::render
