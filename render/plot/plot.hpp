// The paper's figures (Figs. 5, 6, 7) drawn on the CPU into an Image: three stacked panels
// sharing the time axis, one curve per run, PID and adaptive overlaid when both are given.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "image.hpp"
#include "plot/axis.hpp"
#include "plot/font.hpp"
#include "plot/plant_trace.hpp"
#include "plot/trace.hpp"

namespace auvtune::render {

struct PlotStyle {
  int width_px = 1200;  // image size, > 0
  int height_px = 900;
  std::filesystem::path font_path = kDefaultFontPath;  // a TrueType face with Greek letters
  std::string title;                                   // empty: the figure's own title
  // Text sizes and margins are given for 1200 x 900 and scale with min(w/1200, h/900), so a
  // smaller image keeps the same proportions.
  double title_px = 26.0;
  double label_px = 21.0;  // axis labels
  double tick_px = 18.0;   // tick labels
  double legend_px = 19.0;
  double line_width_px = 2.0;  // curves (also scaled)
  // Run i is drawn in run_colours[i % size]: the Okabe-Ito palette, told apart by colour-blind
  // readers (blue, vermilion, bluish green, reddish purple, orange).
  std::vector<Rgba> run_colours = {
      {0, 114, 178}, {213, 94, 0}, {0, 158, 115}, {204, 121, 167}, {230, 159, 0}};
  Rgba setpoint_colour{30, 30, 30};  // the desired attitude, dashed
  Rgba limit_colour{120, 120, 120};  // +-torque limit, dashed
  Rgba grid_colour{228, 228, 228};
  Rgba span_colour{255, 222, 173};  // marked intervals (disturbance pulses), shaded
  Rgba text_colour{0, 0, 0};
  Rgba background{255, 255, 255};
  bool rates_deg_per_s = false;  // plot_rates: deg/s instead of the paper's rad/s
};

// A legend entry: the sample line drawn in `swatch`, the label beside it in `text`.
struct LegendEntry {
  std::string label;
  Rgba colour;
  PixelBox swatch;
  PixelBox text;
};

// Every string drawn and its layout box, so that tests can find text and check overlaps.
struct TextItem {
  std::string text;
  PixelBox box;
};

struct Figure {
  Image image;
  std::vector<PanelGeometry> panels;  // top to bottom
  std::vector<LegendEntry> legend;
  std::vector<TextItem> texts;  // title, axis and tick labels, legend, limit labels
  PixelBox title_box;
};

// An interval of the time axis marked on a figure (a disturbance pulse): shaded, labelled.
struct TimeSpan {
  double t0_s = 0.0, t1_s = 0.0;
  std::string label;  // drawn at the top of the first panel; may be empty
};

// Fig. 5: roll, pitch and yaw (deg) against t (s), each run's actual attitude solid and the
// desired attitude dashed (drawn once when the runs share it).
Figure plot_attitude(const std::vector<RunTrace>& runs, const PlotStyle& style = {});
// Fig. 5 with `marks` shaded (the disturbance pulses); no marks: plot_attitude's figure. (A name
// of its own: plot_attitude's address stays one function's, for the callers that take it.)
Figure plot_attitude_marked(const std::vector<RunTrace>& runs, const PlotStyle& style,
                            const std::vector<TimeSpan>& marks);
// Fig. 6: body rates p, q, r in rad/s (or deg/s, see PlotStyle); the axis label names the unit.
Figure plot_rates(const std::vector<RunTrace>& runs, const PlotStyle& style = {});
// Fig. 7: control moments tau_x, tau_y, tau_z (N m) with the +-torque limit drawn and labelled.
Figure plot_moments(const std::vector<RunTrace>& runs, const PlotStyle& style = {});

// All three throw std::invalid_argument for an empty list, a bad trace (validate_trace) or a
// bad style field, and FontError when the font cannot be read. Non-finite samples leave gaps.

// The plant's figures (PLANT.md; issue 12), with the same errors (validate_plant_trace).
//
// Thrust of one run with thrusters: the thrust per thruster (N) with the thrusters' limits drawn
// and labelled (legend: f1 ... fn while eight colours last, "f3 = f1" for a thrust equal to an
// earlier one's, which hides it), then per axis the torque demanded of the thrusters (dashed)
// against the torque they produce (solid), so that a direction the layout cannot produce (the
// default layout's roll) shows as a dashed curve over a flat zero. std::invalid_argument if it
// has no thrusters.
Figure plot_thrust(const PlantTrace& run, const PlotStyle& style = {},
                   const std::vector<TimeSpan>& marks = {});
// Measured minus true attitude (deg) per axis, runs with sensors overlaid (others skipped;
// std::invalid_argument if none has them).
Figure plot_measured(const std::vector<PlantTrace>& runs, const PlotStyle& style = {},
                     const std::vector<TimeSpan>& marks = {});

}  // namespace auvtune::render
