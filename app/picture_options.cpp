#include "picture_options.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "scene/scene_renderer.hpp"

namespace auvtune::app {
namespace fs = std::filesystem;
namespace {

double parse_time(const std::string& v) {
  char* end = nullptr;
  const double t = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !std::isfinite(t))
    throw UsageError("--t " + v + " is not a finite number of seconds");
  return t;
}

}  // namespace

void add_picture_flags(FlagSet& flags, bool snapshot) {
  flags.value("--scenario", "scenario name or file")
      .list("--set", "PATH=JSON: override one config value")
      .value("--config-dir", "the config folder")
      .value("--out", "the folder the pictures go to (created)")
      .value("--camera", "iso, side, top or chase");
  if (snapshot) {
    flags.value("--controller", "pid or adaptive")
        .list("--t", "sim time of a picture, s (repeatable; default: the end of the run)")
        .value("--size", "WxH, each side 1 to 4096 (default 1280x720)");
  } else {
    flags.value("--controllers", "pid, adaptive, or pid,adaptive (default)");
  }
}

PictureOptions picture_options(const Flags& f, bool snapshot) {
  PictureOptions o;
  o.load.config_dir = config_dir_of(f);
  o.load.scenario = f.get("--scenario").value_or("paper-table4");
  o.load.sets = f.all("--set");
  if (auto v = f.get("--out")) o.out = *v;
  if (auto c = f.get("--camera")) {
    const auto cam = render::parse_camera(*c);
    if (!cam) throw UsageError("--camera " + *c + " is not a camera; valid: iso, side, top, chase");
    o.camera = *cam;
  }
  o.controllers = {"pid", "adaptive"};
  if (snapshot) {
    if (auto c = f.get("--controller")) o.controller = controller_name("--controller", *c);
    for (const auto& t : f.all("--t")) o.times_s.push_back(parse_time(t));
    if (auto v = f.get("--size")) {
      try {
        std::tie(o.width_px, o.height_px) = render::parse_size("--size", *v);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }
  } else if (auto v = f.get("--controllers")) {
    o.controllers.clear();
    const std::string& list = *v;
    size_t start = 0;
    while (start <= list.size()) {
      const size_t comma = std::min(list.find(',', start), list.size());
      const std::string c = list.substr(start, comma - start);
      if (c != "pid" && c != "adaptive")
        throw UsageError("--controllers " + list + ": '" + c +
                         "' is not a controller; valid: pid, adaptive, or pid,adaptive");
      if (std::find(o.controllers.begin(), o.controllers.end(), c) != o.controllers.end())
        throw UsageError("--controllers " + list + " names " + c + " twice");
      o.controllers.push_back(c);
      start = comma + 1;
    }
  }
  if (!o.out) throw UsageError(std::string(snapshot ? "snapshot" : "report") + " needs --out DIR");
  if (snapshot && o.controller) o.load.sets.push_back("controller=\"" + *o.controller + "\"");
  render::default_mesh_path();  // a bad AUVTUNE_ASSETS_DIR fails before --out is made and the runs
  return o;
}

void check_out(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw UsageError("--out " + dir.string() + " cannot be created: " +
                     (ec ? ec.message() : std::string("not a directory")));
  // A folder that exists may still refuse files (read-only, /proc): try one.
  const fs::path probe = dir / ".auvtune-write-test";
  if (!std::ofstream(probe)) throw UsageError("--out " + dir.string() + " is not writable");
  fs::remove(probe, ec);
}

}  // namespace auvtune::app
