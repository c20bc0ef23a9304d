// The figures of a linear analysis (issue 14), drawn with plot/chart: the pole map in the
// s-plane with damping and natural-frequency guides (all poles, and the slow ones close up),
// and the Bode magnitude and phase of each axis's loop with its margins marked and the frequency
// response measured on the engine on top.
#pragma once

#include <string>
#include <vector>

#include "plot/chart.hpp"
#include "studies/analysis/analysis.hpp"

namespace auvtune::render {

struct AnalysisFigure {
  std::string name;  // file stem: poles, poles_slow, bode_magnitude, bode_phase
  Chart chart;
};

// The roll, pitch and yaw colours of these figures (the pixel tests look for them).
inline const std::vector<Rgba> kAxisColours = {{0, 114, 178}, {213, 94, 0}, {0, 158, 115}};

std::vector<AnalysisFigure> analysis_figures(const studies::analysis::AnalysisResult& r,
                                             const PlotStyle& style = {});

}  // namespace auvtune::render
