// `auvtune`: one CLI11 parser with a subcommand per command (app/*_command.cpp).
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "commands.hpp"
#include "version.hpp"

namespace {

using namespace auvtune::app;

// CLI11's own message for a flag without its value ("--scenario: 1 required TEXT missing") in the
// words of every other usage error.
std::string parse_error_text(const CLI::ParseError& e) {
  const std::string what = e.what();
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) && what.find("required") != std::string::npos &&
      what.find("missing") != std::string::npos)
    return what.substr(0, what.find(':')) + " needs a value";
  return what;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"auvtune: simulator and tuning tool for the attitude controllers of a small AUV"};
  app.require_subcommand(0, 1);
  app.allow_extras();
  app.footer(usage_text());
  // The project version and the commit the build was configured from (engine/CMakeLists.txt).
  app.set_version_flag("--version", std::string("auvtune ") + auvtune::engine::engine_version());
  const std::vector<Command> commands = {add_run_command(app),      add_compare_command(app),
                                         add_sweep_command(app),    add_tune_command(app),
                                         add_analyze_command(app),
                                         add_snapshot_command(app),
                                         add_report_command(app),   add_serve_command(app)};
  if (argc < 2 || std::string(argv[1]) == "help") {
    std::fputs(usage_text(), argc < 2 ? stderr : stdout);
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // the help of the command asked about, on stdout, exit 0
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);  // on stdout, exit 0
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "usage error: %s (auvtune --help shows the usage)\n", parse_error_text(e).c_str());
    return kExitBadInput;
  }
  try {
    for (const auto& c : commands)
      if (c.cli->parsed()) return c.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitFailure;
  }
  const auto extra = app.remaining();
  std::fprintf(stderr, "usage error: unknown command '%s'; valid: run, compare, sweep, snapshot, report, serve, help\n",
               extra.empty() ? "" : extra.front().c_str());
  return kExitBadInput;
}
