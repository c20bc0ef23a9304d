#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands.hpp"
#include "report_command.hpp"
#include "serve_command.hpp"

namespace {

void print_all_usage() {
  auvtune::cli::print_usage();
  auvtune::render::print_render_usage();
  std::fputs("exit codes: 0 ok, 2 bad input, 3 the run diverged (partial results written)\n", stderr);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace auvtune::cli;
  if (argc < 2) {
    print_all_usage();
    return kExitBadInput;
  }
  const std::string command = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (command == "run") return run_command(args);
    if (command == "compare") return compare_command(args);
    if (command == "serve") return auvtune::server::serve_command(args);
    if (command == "sweep") return sweep_command(args);
    if (command == "snapshot") return auvtune::render::snapshot_command(args);
    if (command == "report") return auvtune::render::report_command(args);
    if (command == "--help" || command == "-h" || command == "help") {
      print_all_usage();
      return kExitOk;
    }
    std::fprintf(stderr, "usage error: unknown command '%s'; valid: run, compare, sweep, snapshot, report, serve, help\n",
                 command.c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitFailure;
  }
}
