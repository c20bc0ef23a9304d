// The markdown tables of a run's metrics: what `auvtune run` and `auvtune compare` print, and
// what the reports (render/report) embed, from one place.
#pragma once

#include <string>
#include <vector>

#include "metrics.hpp"

#include "io/engine_types.hpp"

namespace auvtune::io {

// One row per segment: target, 2 % and 5 % settling, overshoot, IAE, final error.
std::string run_table_md(const RunMetrics& m);

struct Comparison {
  std::string table_md;  // one row per segment, PID and adaptive side by side
  std::string verdict;   // one sentence, from the numbers (no trailing full stop)
};
// More steps settled to 2 % wins; on a tie, the lower mean 2 % settling time over the steps both
// settled.
Comparison compare_tables(const RunMetrics& pid, const RunMetrics& adaptive);

// The plant's parts that are on, one line each ("" when all are off, MODEL.md's plant), with the
// thruster layout's reach (rank, unreachable wrench directions).
std::string plant_summary_md(const PlantConfig& plant);
// Per disturbance pulse: peak deviation, recovery into 0.5 deg, IAE; per thruster: share of time
// at a limit. One column group per run given (labels name them). "" when there is nothing.
std::string plant_metrics_md(const std::vector<std::string>& labels,
                             const std::vector<const RunMetrics*>& runs);

}  // namespace auvtune::io
