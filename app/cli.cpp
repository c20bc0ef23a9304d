#include "cli.hpp"

#include <cstdio>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "io/config_json.hpp"

namespace auvtune::app {

int exit_code_of(const char* failure_prefix, const std::function<int()>& body) {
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

long long whole_number(const std::string& flag, const std::string& text, long long lo, long long hi) {
  const std::string valid =
      "; valid: a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(text.c_str(), &end, 10);
  // strtoll alone would take leading white space or a '+'.
  const bool digits = !text.empty() && (std::isdigit(static_cast<unsigned char>(text[0])) ||
                                        (text[0] == '-' && text.size() > 1));
  if (!digits || *end != '\0' || errno == ERANGE) {
    throw UsageError(flag + " " + text + " is not a whole number" + valid);
  }
  if (n < lo || n > hi) throw UsageError(flag + " " + text + " is out of range" + valid);
  return n;
}

double number(const std::string& flag, const std::string& text, double lo, double hi) {
  char range[96];
  std::snprintf(range, sizeof range, "; valid: [%.15g, %.15g]", lo, hi);
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(x))
    throw UsageError(flag + " " + text + " is not a finite number" + range);
  if (!(x >= lo && x <= hi)) throw UsageError(flag + " " + text + " is out of range" + range);
  return x;
}

std::string controller_name(const std::string& flag, const std::string& text) {
  if (text != "pid" && text != "adaptive")
    throw UsageError(flag + " " + text + " is not a controller; valid: pid, adaptive");
  return text;
}

std::optional<std::string> Flags::get(const std::string& flag) const {
  const auto it = values.find(flag);
  return it == values.end() ? std::nullopt : std::optional<std::string>(it->second);
}

const std::vector<std::string>& Flags::all(const std::string& flag) const {
  static const std::vector<std::string> kNone;
  const auto it = lists.find(flag);
  return it == lists.end() ? kNone : it->second;
}

std::string config_dir_of(const Flags& f) {
  if (auto d = f.get("--config-dir")) return *d;
  return io::default_config_dir();
}

FlagSet::FlagSet(CLI::App* command) : command_(command) {
  // Words CLI11 does not know are kept, so collect() can name the first in our own words.
  command_->allow_extras();
}

namespace {
// "--config-dir" -> "CONFIG-DIR": what --help shows after the flag.
std::string metavar(const std::string& flag) {
  std::string m;
  for (char c : flag.substr(flag.find_first_not_of('-'))) m += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return m;
}
}  // namespace

FlagSet& FlagSet::value(const std::string& flag, const std::string& help) {
  value_options_[flag] = command_->add_option(flag, values_[flag], help)
                            ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast)
                            ->type_name(metavar(flag));
  return *this;
}

FlagSet& FlagSet::list(const std::string& flag, const std::string& help) {
  command_->add_option(flag, lists_[flag], help)->allow_extra_args(false)->type_name(metavar(flag) + "...");
  return *this;
}

FlagSet& FlagSet::toggle(const std::string& flag, const std::string& help) {
  command_->add_flag(flag, toggles_[flag], help);
  return *this;
}

FlagSet& FlagSet::operand(const std::string& name, const std::string& help) {
  command_->add_option(name, operands_, help)->type_name("");
  takes_operands_ = true;
  return *this;
}

Flags FlagSet::collect() const {
  for (const auto& extra : command_->remaining()) {
    if (extra.size() > 1 && extra[0] == '-') throw UsageError("unknown option '" + extra + "'");
    if (!takes_operands_)
      throw UsageError(command_->get_name() + " takes no operand; got '" + extra + "'");
  }
  Flags f;
  for (const auto& [flag, opt] : value_options_)
    if (opt->count() > 0) f.values[flag] = values_.at(flag);
  for (const auto& [flag, v] : lists_)
    if (!v.empty()) f.lists[flag] = v;
  for (const auto& [flag, on] : toggles_)
    if (on) f.switches.insert(flag);
  f.operands = operands_;
  return f;
}

std::string duration_text(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s) / 3600,
                  static_cast<int>(s) / 60 % 60);
  return buf;
}

// A whole number in [lo, hi] from a flag or variable; `valid` replaces the default range text.
uint64_t parse_count(const std::string& flag, const std::string& v, uint64_t lo, uint64_t hi,
                     std::string valid) {
  if (valid.empty())
    valid = "; valid: a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!v.empty() && v[0] == '-')
    throw engine::ConfigError(flag, "usage error: " + flag + " " + v + " is negative" + valid);
  char* end = nullptr;
  errno = 0;
  const unsigned long long n = std::strtoull(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno == ERANGE)
    throw engine::ConfigError(flag, "usage error: " + flag + " " + v + " is not a whole number" + valid);
  if (n < lo || n > hi)
    throw engine::ConfigError(flag, "usage error: " + flag + " " + v + " is out of range" + valid);
  return n;
}

}  // namespace auvtune::app
