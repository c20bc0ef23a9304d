// `auvtune snapshot` and `auvtune report` (issue 5): pictures of a headless run, no display
// needed. Exit codes as for `auvtune run`: 0 ok, 2 bad input (one line naming the flag and the
// valid range; nothing is written), 3 a run diverged (what it had is pictured), 1 anything else.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace auvtune::render {

int snapshot_command(const std::vector<std::string>& args);
int report_command(const std::vector<std::string>& args);
void print_render_usage();

}  // namespace auvtune::render
