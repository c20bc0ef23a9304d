// `auvtune run` and `auvtune compare`. Exit codes: 0 ok, 2 bad input (usage or config),
// 3 the run diverged (what it had is written), 1 anything else (an I/O failure).
#pragma once

#include <string>
#include <vector>

namespace auvtune::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitDiverged = 3;

int run_command(const std::vector<std::string>& args);
int compare_command(const std::vector<std::string>& args);
void print_usage();

}  // namespace auvtune::cli

#include "sweep_command.hpp"  // `auvtune sweep`, dispatched beside run and compare
