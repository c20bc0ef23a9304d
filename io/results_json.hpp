// JSON shapes of run results: metrics tables and the engine report.
#pragma once

#include "metrics.hpp"
#include "runner.hpp"
#include "config_json.hpp"

#include "io/engine_types.hpp"

namespace auvtune::io {

Json to_json(const AxisMetrics& m);
Json to_json(const SegmentMetrics& m);
Json to_json(const RunMetrics& m);
// Per pulse: peak deviation, recovery into 0.5 deg, IAE; per thruster: share of time at a limit.
Json to_json(const PlantMetrics& m);
// The `engine` report of a run (`auvtune run --json`, experiments): steps, wall time of the
// simulation loop, divergence, contacts, final Theta-hat.
Json engine_report(const RunResult& r, double wall_s, const Config& cfg);

}  // namespace auvtune::io
