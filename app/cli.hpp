// What every `auvtune` command shares at its edge (issue 11): the exit codes, the usage error,
// the one mapping of errors to exit codes, the value parsers whose messages name the flag and
// the valid range, and the flags a command declares on its CLI11 subcommand.
//
// CLI11 gives the structure (subcommands, --help on each, a flag that lacks its value, words no
// command takes); the values are read here, so every message keeps one style:
// `usage error: --every 0 is out of range; valid: a whole number in [1, 1000000]`, exit 2.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "config.hpp"

namespace auvtune::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // an I/O failure, failed runs
inline constexpr int kExitBadInput = 2;  // bad usage or config: one line naming the field
inline constexpr int kExitDiverged = 3;  // the run diverged; what it had is written

// A flag or operand the command cannot take; what() names it and the valid values. An
// invalid_argument, as the libraries' own parsers throw (render::parse_size).
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// Runs a command body and turns what it throws into the exit code and its one line on stderr;
// `failure_prefix` starts the line of an unexpected error ("error", "snapshot failed").
int exit_code_of(const char* failure_prefix, const std::function<int()>& body);

// A whole number in [lo, hi] ("--every 10x" and "--port 80.5" are refused).
long long whole_number(const std::string& flag, const std::string& text, long long lo, long long hi);
// A finite number in [lo, hi].
double number(const std::string& flag, const std::string& text, double lo, double hi);
// "pid" or "adaptive".
std::string controller_name(const std::string& flag, const std::string& text);
// A whole number in [lo, hi] from a flag or variable (ConfigError naming `flag`); `valid`
// replaces the default range text.
uint64_t parse_count(const std::string& flag, const std::string& v, uint64_t lo, uint64_t hi,
                     std::string valid = "");
// "42s", "3m07s", "2h05m": an ETA on a progress line.
std::string duration_text(double s);

// What a command's flags received: the last value of a single-valued flag, every value of a
// repeatable one, the switches given, and the operands (words that are not flags).
struct Flags {
  std::map<std::string, std::string> values;
  std::map<std::string, std::vector<std::string>> lists;
  std::set<std::string> switches;
  std::vector<std::string> operands;

  std::optional<std::string> get(const std::string& flag) const;
  const std::vector<std::string>& all(const std::string& flag) const;
  bool has(const std::string& flag) const { return switches.count(flag) > 0; }
};

// --config-dir, else io::default_config_dir(), looked up only then: the flag wins over a bad
// AUVTUNE_CONFIG_DIR, and a binary with no config folder of its own works with the flag.
std::string config_dir_of(const Flags& f);

// Declares a command's flags on its CLI11 subcommand and collects them after parsing.
class FlagSet {
 public:
  explicit FlagSet(CLI::App* command);
  FlagSet& value(const std::string& flag, const std::string& help);  // the last one wins
  FlagSet& list(const std::string& flag, const std::string& help);   // repeatable
  FlagSet& toggle(const std::string& flag, const std::string& help);
  FlagSet& operand(const std::string& name, const std::string& help);
  // Throws UsageError for an option the command does not take ("unknown option '--zoom'") or a
  // word where it takes none.
  Flags collect() const;
  CLI::App* command() const { return command_; }

 private:
  CLI::App* command_;
  // std::map: the addresses CLI11 writes to stay put.
  std::map<std::string, std::string> values_;
  std::map<std::string, CLI::Option*> value_options_;
  std::map<std::string, std::vector<std::string>> lists_;
  std::map<std::string, bool> toggles_;
  std::vector<std::string> operands_;
  bool takes_operands_ = false;
};

// A registered command: its subcommand and what runs when it was the one parsed.
struct Command {
  CLI::App* cli;
  std::function<int()> run;
};

}  // namespace auvtune::app
