// The layered config files (vehicle, controllers, tank, physics, then the scenario), --set on
// top, and the names of the shipped scenarios: what turns a LoadRequest into a validated Config.
#include <algorithm>
#include <filesystem>
#include <sstream>

#include "io/config_detail.hpp"
#include "io/data_dirs.hpp"
#include "io/config_json.hpp"
#include "io/json_text.hpp"

namespace auvtune::io {
using namespace detail;

std::string normalize_config_path(const std::string& path) {
  std::string out;
  for (char c : path) {
    if (c == '[') out += '.';
    else if (c != ']') out += c;
  }
  return out;
}

bool config_paths_overlap(const std::string& a, const std::string& b) {
  const std::string& shorter = a.size() <= b.size() ? a : b;
  const std::string& longer = a.size() <= b.size() ? b : a;
  return longer.compare(0, shorter.size(), shorter) == 0 &&
         (longer.size() == shorter.size() || longer[shorter.size()] == '.');
}

std::optional<Json> read_json_file(const std::filesystem::path& path) {
  try {
    return parse_json_file(path);
  } catch (const JsonTextError&) {
    return std::nullopt;
  }
}

void apply_set(Json& doc, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set", "config error: --set " + assignment +
                                   " is not PATH=VALUE; valid: e.g. --set physics.dt=0.0005");
  }
  // Error messages name rows as schedule[2]; accept that spelling as well as schedule.2.
  const std::string path = normalize_config_path(assignment.substr(0, eq));
  const std::string text = assignment.substr(eq + 1);
  Json* node = &doc;
  std::string walked;
  std::stringstream parts(path);
  for (std::string key; std::getline(parts, key, '.');) {
    if (node->is_array()) {
      const bool digits = !key.empty() && key.size() <= 9 &&
                          std::all_of(key.begin(), key.end(), ::isdigit);
      const size_t index = digits ? std::stoul(key) : node->size();
      if (index >= node->size()) {
        fail(walked + "[" + key + "]",
             node->empty() ? "does not exist; " + walked + " is an empty list"
                           : "is not an index of " + walked + "; valid: 0 to " +
                                 std::to_string(node->size() - 1));
      }
      node = &(*node)[index];
      walked += "[" + key + "]";
      continue;
    } else if (node->is_object() && node->contains(key)) {
      node = &(*node)[key];
    } else if (!node->is_object()) {
      fail(join(walked, key), "does not exist: " + walked + " = " + show(*node) +
                                  " is a value, not an object");
    } else {
      std::vector<std::string> known;
      for (auto k = node->begin(); k != node->end(); ++k) known.push_back(k.key());
      fail_unknown_key(walked, key, known, "--set");
    }
    walked = join(walked, key);
  }
  Json value;
  try {
    value = parse_json(text);
  } catch (const JsonTextError& e) {
    if (e.kind() == JsonTextError::Kind::kTooDeep || e.kind() == JsonTextError::Kind::kDuplicateKey)
      throw ConfigError(path, "config error: --set " + path + "=...: " + e.what());
    // A bare word (--set controllers.pid.error_frame=ned), or a numeral out of double's range,
    // which the reader then reports as not finite, with the field's valid range.
    value = text;
  }
  *node = value;
  settle_vehicle_defaults(doc, path, value);
}

Json load_config_json(const LoadRequest& req) {
  namespace fs = std::filesystem;
  const fs::path dir(req.config_dir);
  if (!fs::is_directory(dir)) {
    throw ConfigError("--config-dir", "config error: config directory " + req.config_dir +
                                          " does not exist");
  }
  Json doc = to_json(Config{});
  for (const char* section : {"vehicle", "controllers", "tank", "physics"}) {
    const fs::path file = dir / (std::string(section) + ".json");
    if (!fs::exists(file)) continue;
    const Json patch = parse_file(file);
    merge_checked(doc[section], patch, file.string(), section);
    settle_vehicle_defaults(doc, section, patch);
  }
  fs::path scenario_file(req.scenario);
  const bool is_path = req.scenario.find('/') != std::string::npos ||
                       scenario_file.extension() == ".json";
  if (!is_path) scenario_file = dir / "scenarios" / (req.scenario + ".json");
  if ((is_path && req.names_only) || !fs::exists(scenario_file)) {
    std::string available;
    for (const auto& n : scenario_names(req.config_dir)) available += (available.empty() ? "" : ", ") + n;
    throw ConfigError("--scenario", "config error: --scenario " + req.scenario +
                                        (is_path ? " is a path" : " not found") + "; valid: " +
                                        (req.names_only ? "" : "a file, or ") + "one of: " + available);
  }
  Json scenario = parse_file(scenario_file);
  merge_checked(doc, scenario, scenario_file.string());
  settle_vehicle_defaults(doc, "", scenario);
  if (!(scenario.contains("scenario") && scenario["scenario"].contains("name")))
    doc["scenario"]["name"] = scenario_file.stem().string();
  for (const auto& s : req.sets) apply_set(doc, s);
  return doc;
}

std::vector<std::string> scenario_names(const std::string& config_dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(config_dir) / "scenarios", ec))
    if (e.path().extension() == ".json") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

Config load_config(const LoadRequest& req) { return config_from_json(load_config_json(req)); }

std::string default_config_dir() { return data_dir(DataDir::kConfig).string(); }

}  // namespace auvtune::io
