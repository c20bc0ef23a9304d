#pragma once

#include <string>
#include <vector>

namespace auvtune::server {
// Exit codes as the other commands: 0 stopped cleanly, 2 bad input, 1 could not serve.
int serve_command(const std::vector<std::string>& args);
}
