#include "spec_fields.hpp"

#include <cmath>
#include <filesystem>
#include <limits>

namespace auvtune::studies {

std::string show(const Json& v) {
  std::string s = v.dump(-1, ' ', false, Json::error_handler_t::replace);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

void fail(const std::string& field, const std::string& what) {
  throw ConfigError(field, "spec error: " + field + " " + what);
}

ConfigError rephrase(const ConfigError& e, const std::string& field, const std::string& context) {
  std::string msg = e.what();
  for (const char* from_text : {" in --set", " in the sweep spec", " in the spec"}) {
    const std::string from = from_text;
    for (size_t pos = msg.find(from); pos != std::string::npos; pos = msg.find(from))
      msg.erase(pos, from.size());
  }
  return ConfigError(field, "spec error: " + field + context + ": " + msg);
}

ConfigError prefixed(const ConfigError& e, const std::string& prefix) {
  const std::string field = prefix + "." + e.field();
  std::string msg = e.what();
  const std::string head = "spec error: " + e.field();
  if (msg.rfind(head, 0) == 0)
    msg = "spec error: " + field + msg.substr(head.size());
  else
    msg = "spec error: " + field + ": " + msg;
  return ConfigError(field, msg);
}

void check_keys(const Json& obj, const std::string& path, std::initializer_list<const char*> keys) {
  check_keys(obj, path, std::vector<const char*>(keys));
}

void check_keys(const Json& obj, const std::string& path, const std::vector<const char*>& keys) {
  if (!obj.is_object())
    fail(path.empty() ? "(root)" : path, "= " + show(obj) + " is not an object");
  Json tmpl = Json::object();
  for (const char* k : keys) tmpl[k] = nullptr;
  try {
    io::merge_checked(tmpl, obj, "the spec", path);
  } catch (const ConfigError& e) {
    std::string msg = e.what();
    const std::string prefix = "config error: ";
    if (msg.rfind(prefix, 0) == 0) msg = "spec error: " + msg.substr(prefix.size());
    throw ConfigError(e.field(), msg);
  }
}

std::string join_index(const std::string& path, size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

double read_finite(const Json& v, const std::string& field) {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    fail(field, "= " + show(v) + " is not a finite number");
  return v.get<double>();
}

uint64_t read_count(const Json& v, const std::string& field, uint64_t lo, uint64_t hi) {
  const std::string valid =
      "; valid: a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0)
    fail(field, "= " + show(v) + " is negative" + valid);
  if (v.is_number_float() && std::isfinite(v.get<double>()) && v.get<double>() < 0)
    fail(field, "= " + show(v) + " is negative" + valid);
  if (!v.is_number_unsigned()) fail(field, "= " + show(v) + " is not a whole number" + valid);
  const uint64_t n = v.get<uint64_t>();
  if (n < lo || n > hi) {
    if (n == 0) fail(field, "= 0 is empty" + valid);
    fail(field, "= " + show(v) + " is out of range" + valid);
  }
  return n;
}

std::string read_string(const Json& spec, const char* key, const std::string& dflt) {
  if (!spec.contains(key)) return dflt;
  const Json& v = spec[key];
  if (!v.is_string() || v.get<std::string>().empty() || v.get<std::string>().size() > 200)
    fail(key, "= " + show(v) + " is not a string; valid: 1 to 200 characters");
  return v.get<std::string>();
}

bool read_bool(const Json& v, const std::string& field) {
  if (!v.is_boolean()) fail(field, "= " + show(v) + " is not a boolean; valid: true, false");
  return v.get<bool>();
}

uint64_t checked_mul(uint64_t a, uint64_t b) {
  if (a != 0 && b > std::numeric_limits<uint64_t>::max() / a)
    return std::numeric_limits<uint64_t>::max();
  return a * b;
}

std::string resolve_scenario(const std::string& scenario, const std::string& spec_dir,
                             bool names_only) {
  namespace fs = std::filesystem;
  const bool is_path =
      scenario.find('/') != std::string::npos || fs::path(scenario).extension() == ".json";
  if (is_path && !names_only && fs::path(scenario).is_relative())
    return (fs::path(spec_dir) / scenario).string();
  return scenario;
}

Json scenario_base_doc(const std::string& scenario_in, const std::string& field,
                       const std::string& config_dir, const std::string& spec_dir,
                       bool names_only) {
  const std::string scenario = resolve_scenario(scenario_in, spec_dir, names_only);
  try {
    return io::load_config_json({config_dir, scenario, {}, names_only});
  } catch (const ConfigError& e) {
    // The engine names the CLI flag; here the field is the spec's.
    const std::string msg = e.what(), from = "config error: --scenario ";
    if (e.field() == "--scenario" && msg.rfind(from, 0) == 0)
      throw ConfigError(field, "spec error: " + field + " = " + msg.substr(from.size()));
    throw;
  }
}

}  // namespace auvtune::studies
