// Named gain presets (issue 16): one controller's gains under a name, kept in the data folder
// (presets/NAME.json, written atomically) so that they outlive the server and every client sees
// the same list. Validated with the gains API's own reader, so a preset is always one that
// PUT /api/gains would take. Used from the disk thread only (the routes' on_disk).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "io/config_json.hpp"

namespace auvtune::server {

class PresetStore {
 public:
  static constexpr size_t kMaxPresets = 200;

  explicit PresetStore(const std::filesystem::path& data_dir);

  // {"presets": [{name, controller, gains, updated}, ...]} sorted by name.
  io::Json list() const;
  std::optional<io::Json> get(const std::string& name) const;
  // Creates or replaces NAME from {"controller": "pid"|"adaptive", "gains": {...}}; the gains
  // are read on top of the paper's defaults and stored resolved. Throws engine::ConfigError
  // naming the field (name, controller, gains.<key>); a 201/200 distinction in `created`.
  io::Json put(const std::string& name, const io::Json& body, bool& created);
  // false when there is no such preset.
  bool remove(const std::string& name);

  // A name is 1 to 64 of letters, digits, '-', '_' and '.', not starting with '.': it is a path
  // segment of the URL and a file name as it is.
  static void check_name(const std::string& name);

 private:
  std::filesystem::path dir_;
  std::filesystem::path file_of(const std::string& name) const { return dir_ / (name + ".json"); }
};

}  // namespace auvtune::server
