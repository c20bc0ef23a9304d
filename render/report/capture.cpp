#include "capture.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "io/results_json.hpp"

namespace auvtune::render {
std::string controller_label(engine::ControllerKind k) {
  return k == engine::ControllerKind::kPid ? "PID" : "adaptive";
}

CapturedRun capture_run(const engine::Config& cfg) {
  CapturedRun out;
  out.label = controller_label(cfg.controller);
  out.cfg = cfg;
  engine::Simulation sim(cfg);
  // Reserve the whole run (50 s at 1 kHz is 50,000 samples): no reallocation mid-run.
  out.samples.reserve(static_cast<size_t>(cfg.scenario.duration_s / cfg.control_period_s()) + 2);
  const auto t0 = std::chrono::steady_clock::now();
  const engine::RunResult r = engine::run_to_end(sim, [&](const engine::ControlSample& s) {
    if (s.contact) {
      std::vector<Eigen::Vector3d> pts;
      const engine::ContactSet& cs = sim.contact_set();
      for (int i = 0; i < cs.count; ++i)
        if (cs.points[i].depth0_m > 0.0) pts.push_back(cs.points[i].p0_N_m);
      if (pts.empty()) pts.push_back(s.x.p_N_m);
      out.contacts_N_m.emplace(out.samples.size(), std::move(pts));
    }
    out.samples.push_back(s);
  });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.metrics = r.metrics;
  out.engine_report = engine::io::engine_report(r, wall_s, cfg);
  out.fault = r.fault;
  return out;
}

double run_start_s(const CapturedRun& r) { return r.samples.empty() ? 0.0 : r.samples.front().t_s; }
double run_end_s(const CapturedRun& r) { return r.samples.empty() ? 0.0 : r.samples.back().t_s; }

SceneFrame frame_at(const CapturedRun& r, double t_s, size_t max_trail_points) {
  if (r.samples.empty()) throw std::out_of_range("the run has no samples");
  // Samples are taken before each control step, so the last is one period before the end: a run
  // that was not cut short covers [0, duration], its end pictured by the last sample.
  const double lo = run_start_s(r);
  const double hi = r.fault ? run_end_s(r) : std::max(run_end_s(r), r.cfg.scenario.duration_s);
  const double slack = 1e-9;
  if (!std::isfinite(t_s) || t_s < lo - slack || t_s > hi + slack) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "--t %g is outside the run; valid: [%g, %g] s", t_s, lo, hi);
    throw std::out_of_range(buf);
  }
  const auto it = std::lower_bound(r.samples.begin(), r.samples.end(), t_s - 1e-9,
                                   [](const engine::ControlSample& s, double t) { return s.t_s < t; });
  const size_t k = it == r.samples.end() ? r.samples.size() - 1 : it - r.samples.begin();
  const engine::ControlSample& s = r.samples[k];
  SceneFrame f;
  f.q_NB = s.x.q_NB;
  f.p_N_m = s.x.p_N_m;
  f.q_NB_desired = s.setpoint.attitude.q_ND;
  f.t_s = s.t_s;
  const size_t n = k + 1;
  const size_t stride = std::max<size_t>(1, (n + max_trail_points - 1) / std::max<size_t>(1, max_trail_points));
  f.trail_N_m.reserve(n / stride + 2);
  for (size_t i = 0; i < n; i += stride) f.trail_N_m.push_back(r.samples[i].x.p_N_m);
  if (f.trail_N_m.empty() || (n - 1) % stride != 0) f.trail_N_m.push_back(s.x.p_N_m);
  if (auto c = r.contacts_N_m.find(k); c != r.contacts_N_m.end()) f.contacts_N_m = c->second;
  return f;
}

}  // namespace auvtune::render
