// The report of a run or of PID against adaptive (issue 5, "Interfaces"): the paper's figures
// (Figs. 5, 6, 7), scene snapshots at each setpoint change, the metrics table of `auvtune
// compare` (or of `auvtune run` for one controller), the config used and the engine version.
// Built in memory once, then either written as a folder (index.html, report.md, PNGs,
// config.json) or served as one HTML page with its images inlined.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "capture.hpp"

namespace auvtune::render {

struct ReportOptions {
  int figure_width_px = 1200;
  int figure_height_px = 900;
  int snapshot_width_px = 640;
  int snapshot_height_px = 360;
  CameraPreset camera = CameraPreset::kIso;
  // Snapshots are taken this long after each setpoint change: the vehicle on its way, the ghost
  // at the new target. The runs must have been captured at those times (capture_run does, for
  // the default; for another delay pass report_frame_times(cfg, delay) as its frame_times_s).
  double snapshot_delay_s = kSnapshotDelay_s;
  std::filesystem::path mesh_path = default_mesh_path();
  // Reports can afford 4x multisampling (about twice the render time of a frame, measured):
  // smoother vehicle edges in print. Live snapshots keep it off for speed.
  int msaa_samples = 4;
  int png_level = 1;
};

struct ReportImage {
  std::string file;     // name in the report folder
  std::string caption;
  std::vector<std::uint8_t> png;
};

// A section after the metrics, for the plant's parts that are on (PLANT.md; issue 12): a heading,
// then paragraphs and tables as in metrics_md.
struct ReportSection {
  std::string title;
  std::string md;
};

// A section with figures after the report's own: a controller's linear analysis
// (analysis_figures.hpp) or a tune's (tune_section.hpp builds it from a tune folder): a heading,
// paragraphs and tables as in metrics_md, and its figures.
struct FigureSection {
  std::string title;
  std::string md;
  std::vector<ReportImage> figures;
};

struct Report {
  std::string title;
  std::string scenario;
  std::vector<std::string> controllers;  // labels, in order
  std::vector<ReportImage> figures;
  std::vector<ReportImage> snapshots;    // per setpoint change, each run in turn
  int snapshot_columns = 1;              // runs side by side
  std::string metrics_md;                // the table, and the verdict for two runs
  // "Disturbance pulses" when the plant has pulses: per pulse and controller the error at its
  // start, the peak deviation, the recovery into PlantMetrics::kRecoveryBand_deg and the IAE of
  // RunMetrics::plant ("%.3f" each; "not recovered" for no recovery time). "Thrusters" with
  // thrusters: the layout's rank and the directions it cannot produce, and each thruster's share
  // of samples at a limit ("%.1f %"). None for the paper's plant.
  std::vector<ReportSection> plant_sections;
  // After the figures: the linear analysis per controller, then `auvtune report --tune DIR`.
  std::vector<FigureSection> figure_sections;
  std::string config_json;               // the base config, pretty-printed
  std::string engine_version;
  std::vector<std::string> notes;        // faults, contacts
};

// Runs must share the scenario (the schedule the snapshots follow). Figures: Figs. 5, 6, 7, then
// with thrusters "thrust-<pid|adaptive>.png" per run (plot_thrust), with sensors
// "measured-attitude.png" (plot_measured); disturbance pulses are shaded on Fig. 5 and on those.
// Throws std::invalid_argument for an empty list, RenderError or FontError if a picture cannot be
// made, std::logic_error if a run lacks the frame of a snapshot time (captured for another
// snapshot_delay_s).
Report build_report(const std::vector<CapturedRun>& runs, const ReportOptions& options = {});

std::string report_markdown(const Report& r);
// inline_images: the PNGs as data: URIs, so the page stands alone; otherwise by file name.
std::string report_html(const Report& r, bool inline_images);
// index.html, report.md, config.json and the PNGs into `dir` (created), each file atomically.
void write_report_dir(const Report& r, const std::filesystem::path& dir);

}  // namespace auvtune::render
