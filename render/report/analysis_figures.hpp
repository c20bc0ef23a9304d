// The figures of a linear analysis (issue 14), drawn with plot/chart: the pole map in the
// s-plane with damping and natural-frequency guides (all poles, and the slow ones close up),
// and the Bode magnitude and phase of each axis's loop with its margins marked and the frequency
// response measured on the engine on top.
#pragma once

#include <string>
#include <vector>

#include "plot/chart.hpp"
#include "report.hpp"
#include "studies/analysis/analysis.hpp"

namespace auvtune::render {

struct AnalysisFigure {
  std::string name;     // file stem: poles, poles_slow, bode_magnitude, bode_phase
  std::string caption;  // the chart's title
  Chart chart;
};

// The roll, pitch and yaw colours of these figures (the pixel tests look for them).
inline const std::vector<Rgba> kAxisColours = {{0, 114, 178}, {213, 94, 0}, {0, 158, 115}};

std::vector<AnalysisFigure> analysis_figures(const studies::analysis::AnalysisResult& r,
                                             const PlotStyle& style = {});

// The report's section for one controller: the operating point, the slowest poles, the margins
// per axis and the pole map and Bode figures (files analysis_<controller>_<figure>.png).
FigureSection build_analysis_section(const studies::analysis::AnalysisResult& r, int png_level = 1);

// The analysis a report makes of a run's controller: at the end of the scenario (the state the
// run settles to), the adaptive law's Theta-hat frozen there, no measured response (for speed).
studies::analysis::AnalysisResult report_analysis(const engine::Config& run_config);

}  // namespace auvtune::render
