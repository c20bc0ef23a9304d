// The `auvtune` commands, one file each; main() registers them on one CLI11 parser. Exit codes
// (cli.hpp): 0 ok, 2 bad input (one line naming the field and the valid range), 3 a run
// diverged (what it had is written), 1 anything else (an I/O failure).
#pragma once

#include "cli.hpp"

namespace auvtune::app {

Command add_run_command(CLI::App& app);
Command add_compare_command(CLI::App& app);
Command add_sweep_command(CLI::App& app);
Command add_tune_command(CLI::App& app);
Command add_analyze_command(CLI::App& app);
Command add_snapshot_command(CLI::App& app);
Command add_report_command(CLI::App& app);
Command add_serve_command(CLI::App& app);

// The overview of every command (`auvtune` alone, `auvtune help`, the foot of `--help`).
const char* usage_text();

}  // namespace auvtune::app
