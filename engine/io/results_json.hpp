// JSON shapes of run results: metrics tables and the engine report.
#pragma once

#include "../metrics.hpp"
#include "config_json.hpp"

namespace auvtune::engine::io {

Json to_json(const AxisMetrics& m);
Json to_json(const SegmentMetrics& m);
Json to_json(const RunMetrics& m);

}  // namespace auvtune::engine::io
