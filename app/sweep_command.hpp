// `auvtune sweep run|plan|run-shard|merge|slurm` (issue 6). Exit codes as for `auvtune run`: 0 ok
// (diverged or invalid runs are results, counted in the summary), 2 bad input with one line
// naming the field, 1 an I/O failure, failed runs, or a merge that lacks runs.
#pragma once

#include <string>
#include <vector>

namespace auvtune::cli {

int sweep_command(const std::vector<std::string>& args);
void print_sweep_usage();

}  // namespace auvtune::cli
