// A run kept whole for pictures: every control sample, the contact points where there were any,
// and the metrics. A stored experiment is pictured by running its stored config again: the
// engine is deterministic, so that is the same run at the full control rate (its CSV holds
// 100 Hz), and the report says so if the metrics differ from the stored ones.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/config_json.hpp"
#include "runner.hpp"
#include "scene/scene_renderer.hpp"

namespace auvtune::render {

struct CapturedRun {
  std::string label;  // "PID", "adaptive"
  engine::Config cfg;
  std::vector<engine::ControlSample> samples;  // in time order
  // Contact points (NED) of the samples that had any, by sample index.
  std::map<size_t, std::vector<Eigen::Vector3d>> contacts_N_m;
  engine::RunMetrics metrics;
  engine::io::Json engine_report;  // io::engine_report of the run
  std::optional<std::string> fault;
};

// "PID" or "adaptive".
std::string controller_label(engine::ControllerKind k);

// Runs `cfg` to its end, keeping every control sample.
CapturedRun capture_run(const engine::Config& cfg);

// The samples' times, first and last (one control period before the end of a whole run).
double run_start_s(const CapturedRun& r);
double run_end_s(const CapturedRun& r);

// The scene at time t_s: the first sample at or after t_s (the last one past the end), the
// trail up to it (at most `max_trail_points`, evenly thinned), the desired attitude as the ghost,
// and the contact points of that sample. The span is [0, duration] for a whole run and ends at the
// last sample of one cut short by a fault; outside it, std::out_of_range naming t and the span.
SceneFrame frame_at(const CapturedRun& r, double t_s, size_t max_trail_points = 2000);

}  // namespace auvtune::render
