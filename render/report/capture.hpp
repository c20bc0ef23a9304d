// A run kept for pictures in bounded memory, whatever its length: the figures' series decimated
// while the run goes (TraceDecimator, and PlantTraceDecimator for the plant's figures: every
// sample of a run up to 65,536 samples, min and max per bucket past that), the scene at the
// times asked for before the run, the contact count, and the metrics. A stored experiment is
// pictured by running its stored config again: the engine is deterministic, so that is the same
// run at the full control rate (its CSV holds 100 Hz), and the report says so if the metrics
// differ from the stored ones.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/config_json.hpp"
#include "plot/plant_trace.hpp"
#include "plot/trace.hpp"
#include "runner.hpp"
#include "scene/scene_renderer.hpp"

namespace auvtune::render {

// A report's snapshots are taken this long after each setpoint change: the vehicle on its way,
// the ghost at the new target (ReportOptions::snapshot_delay_s).
inline constexpr double kSnapshotDelay_s = 0.5;

// The times build_report pictures for runs of `cfg`: each setpoint change (every schedule row
// after the first) plus delay_s, in schedule order.
std::vector<double> report_frame_times(const engine::Config& cfg,
                                       double delay_s = kSnapshotDelay_s);

struct CaptureOptions {
  // The times (s) frame_at will be asked for; each keeps the scene of the first sample at or
  // after it (the last sample for a time past it). None: report_frame_times(cfg).
  std::optional<std::vector<double>> frame_times_s;
  // Trail points kept per frame. All the frames' trails together hold at most kTrailBudget
  // points: with very many frames each gets fewer (down to 16).
  std::size_t max_trail_points = 2000;
  static constexpr std::size_t kTrailBudget = std::size_t{1} << 19;  // 12.6 MB
};

struct CapturedFrame {
  double wanted_t_s = 0.0;  // as asked for
  SceneFrame frame;
};

struct CapturedRun {
  std::string label;  // "PID", "adaptive"
  engine::Config cfg;
  RunTrace trace;     // Figs. 5-7's series, labelled and with the torque limit (TraceDecimator)
  // The plant's series (PlantTraceDecimator: thrust and torque with thrusters, the measured
  // attitude with sensors), on the trace's times; none for a plant with neither.
  std::optional<PlantTrace> plant_trace;
  long samples = 0;   // control samples the run took
  double start_s = 0.0, end_s = 0.0;  // times of its first and last sample
  std::vector<CapturedFrame> frames;  // the frames asked for, by wanted time
  long contact_samples = 0;           // samples with some point in a wall
  engine::RunMetrics metrics;
  io::Json engine_report;  // io::engine_report of the run
  std::optional<std::string> fault;
};

// "PID" or "adaptive".
std::string controller_label(engine::ControllerKind k);

// Runs `cfg` to its end. Memory is bounded whatever scenario.duration is: the trace holds at most
// TraceDecimator::max_points() points, the plant trace as many (of at most 16 + 6 + 3 channels),
// the frames' trails at most CaptureOptions::kTrailBudget points, and the frames' contact points
// are those of the frames' own samples.
CapturedRun capture_run(const engine::Config& cfg, const CaptureOptions& options = {});

// The samples' times, first and last (one control period before the end of a whole run).
double run_start_s(const CapturedRun& r);
double run_end_s(const CapturedRun& r);

// The scene at time t_s, which must be one of the capture's frame times: the first sample at or
// after t_s (the last one past the end), the trail up to it (at most `max_trail_points`, evenly
// thinned; never more than the capture kept), the desired attitude as the ghost, and the contact
// points of that sample. The span is [0, duration] for a whole run and ends at the last sample of
// one cut short by a fault; outside it, std::out_of_range naming t and the span. A time inside
// it that was not captured is a caller's mistake: std::logic_error naming it.
SceneFrame frame_at(const CapturedRun& r, double t_s, std::size_t max_trail_points = 2000);

}  // namespace auvtune::render
