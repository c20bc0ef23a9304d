// A report's tuning section (issue 13), read from a tune folder (studies/tune/tuner.hpp): the
// convergence figure (every evaluation's objective, feasible or not, and the best so far), the
// Pareto front when the folder has pareto.csv, and the best gains against the start (best.json).
// Only the folder is read, so `auvtune report --tune DIR` and a server's report can both add it
// for any tune, finished or not, without the spec's config files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/config_json.hpp"
#include "plot/chart.hpp"
#include "report.hpp"

namespace auvtune::render {

struct TuneSectionOptions {
  int figure_width_px = 1200;
  int figure_height_px = 700;
  int png_level = 1;
  std::filesystem::path font_path = kDefaultFontPath;
};

// Colours the tests look for: the best-so-far line and the non-dominated front are drawn in
// these and nothing else in their figures is.
inline constexpr Rgba kBestSoFarColour{0, 158, 115};
inline constexpr Rgba kFrontColour{0, 114, 178};

// One evaluation of evaluations.jsonl, in the tuner's order (eval, then task: the tasks in
// lockstep, as convergence.csv numbers them).
struct TuneEvaluation {
  uint64_t task = 0, eval = 0;
  std::optional<double> objective;
  bool feasible = false;
};

// One row of pareto.csv.
struct TuneParetoRow {
  uint64_t point = 0, task = 0;
  std::optional<double> epsilon;
  double minimised = 0.0, limited = 0.0;  // the two terms
  std::optional<double> objective;
  bool non_dominated = false;
};

struct TuneFolder {
  std::string name;
  bool finished = false;  // best.json is there
  std::vector<TuneEvaluation> evaluations;
  size_t unreadable_lines = 0;   // torn or foreign lines of evaluations.jsonl, left out
  std::optional<io::Json> best;  // best.json
  std::string minimised_label, limited_label;  // pareto.csv's term columns
  std::vector<TuneParetoRow> pareto;           // empty without pareto.csv
};

// Throws engine::ConfigError(field) naming `field` and the folder when it is not a tune folder
// (no plan.json with format studies::tune::kPlanFormat) or a file in it does not read.
TuneFolder read_tune_folder(const std::filesystem::path& dir, const std::string& field = "--tune");

// The figures on their own (the README's Pareto figure comes from the same function).
// plot_tune_pareto throws std::invalid_argument for a folder without a front.
Chart plot_tune_convergence(const TuneFolder& t, const PlotStyle& style);
Chart plot_tune_pareto(const TuneFolder& t, const PlotStyle& style);

// Figures: tune-convergence.png, then tune-pareto.png when the folder has a front.
FigureSection build_tune_section(const TuneFolder& t, const TuneSectionOptions& options = {});
// read_tune_folder then build_tune_section: what a server's report calls for a tune's folder.
FigureSection build_tune_section(const std::filesystem::path& dir,
                               const TuneSectionOptions& options = {},
                               const std::string& field = "--tune");

}  // namespace auvtune::render
