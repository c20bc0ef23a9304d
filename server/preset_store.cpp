#include "preset_store.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "io/atomic_file.hpp"
#include "io/json_text.hpp"
#include "store_ids.hpp"

namespace auvtune::server {
namespace fs = std::filesystem;
using io::Json;

PresetStore::PresetStore(const fs::path& data_dir) : dir_(data_dir / "presets") {
  fs::create_directories(dir_);
}

void PresetStore::check_name(const std::string& name) {
  const bool ok = !name.empty() && name.size() <= 64 && name[0] != '.' &&
                  std::all_of(name.begin(), name.end(), [](unsigned char c) {
                    return std::isalnum(c) || c == '-' || c == '_' || c == '.';
                  });
  if (!ok)
    throw engine::ConfigError("name", "preset name \"" + name.substr(0, 80) +
                                          "\" is not valid; valid: 1 to 64 letters, digits, '-', '_' or '.', "
                                          "not starting with '.'");
}

namespace {
// A preset file as stored, or nothing for a file that is missing or not one of ours.
std::optional<Json> read_preset(const fs::path& file) {
  const auto j = io::parse_json_file(file);
  if (!j || !j->is_object() || !j->contains("name") || !j->contains("controller") || !j->contains("gains"))
    return std::nullopt;
  return *j;
}
}  // namespace

Json PresetStore::list() const {
  std::vector<Json> out;
  for (const auto& e : fs::directory_iterator(dir_)) {
    if (e.path().extension() != ".json") continue;
    if (auto j = read_preset(e.path())) out.push_back(*j);
  }
  std::sort(out.begin(), out.end(), [](const Json& a, const Json& b) { return a["name"] < b["name"]; });
  return {{"presets", out}};
}

std::optional<Json> PresetStore::get(const std::string& name) const {
  check_name(name);
  return read_preset(file_of(name));
}

Json PresetStore::put(const std::string& name, const Json& body, bool& created) {
  check_name(name);
  if (!body.is_object())
    throw engine::ConfigError("body", "the body must be an object {\"controller\": \"pid\"|\"adaptive\", \"gains\": {...}}");
  for (const auto& [key, value] : body.items())
    if (key != "controller" && key != "gains")
      throw engine::ConfigError(key, "unknown key " + key + "; valid keys: controller, gains");
  if (!body.contains("controller") || !body["controller"].is_string() ||
      (body["controller"] != "pid" && body["controller"] != "adaptive"))
    throw engine::ConfigError("controller", "controller must be \"pid\" or \"adaptive\"");
  if (!body.contains("gains") || !body["gains"].is_object())
    throw engine::ConfigError("gains", "gains is missing; valid: an object of this controller's gains");
  const std::string controller = body["controller"];
  // On top of the paper's defaults: the same reader, checks and messages as PUT /api/gains.
  const engine::Config paper;
  const Json gains = controller == "pid"
                         ? io::to_json(io::pid_gains_from_json(body["gains"], paper.controllers.pid, "gains"))
                         : io::to_json(io::adaptive_gains_from_json(body["gains"], paper.controllers.adaptive, "gains"));
  created = !fs::exists(file_of(name));
  if (created) {
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) n += e.path().extension() == ".json";
    if (n >= kMaxPresets)
      throw engine::ConfigError("name", "there are already " + std::to_string(n) + " presets; valid: at most " +
                                            std::to_string(kMaxPresets) + " (delete one first)");
  }
  const Json preset = {{"name", name}, {"controller", controller}, {"gains", gains}, {"updated", now_rfc3339()}};
  io::write_file_atomic(file_of(name), preset.dump(2) + "\n");
  return preset;
}

bool PresetStore::remove(const std::string& name) {
  check_name(name);
  std::error_code ec;
  return fs::remove(file_of(name), ec);
}

}  // namespace auvtune::server
