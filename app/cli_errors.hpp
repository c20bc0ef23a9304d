// What every `auvtune` subcommand shares at its edge: the usage error and the mapping of errors
// to exit codes (commands.hpp): bad usage or config exits 2 with one line, anything else 1.
#pragma once

#include <cstdio>
#include <stdexcept>

#include "commands.hpp"
#include "config.hpp"

namespace auvtune::cli {

// A flag or operand the command cannot take; what() names it and the valid values. An
// invalid_argument, so callers outside the CLI (the server parsing "size") can catch that.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// Runs a command body and turns what it throws into the exit code and its one line on stderr;
// `failure_prefix` starts the line of an unexpected error ("error", "snapshot failed").
template <typename Body>
int exit_code_of(const char* failure_prefix, Body&& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "usage error: %s (auvtune --help shows the usage)\n", e.what());
    return kExitBadInput;
  } catch (const engine::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", failure_prefix, e.what());
    return kExitFailure;
  }
}

}  // namespace auvtune::cli
