// What `auvtune snapshot` and `auvtune report` share: their flags and the output folder check.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli.hpp"
#include "io/config_json.hpp"
#include "scene/camera.hpp"

namespace auvtune::app {

struct PictureOptions {
  io::LoadRequest load;
  std::optional<std::string> controller;        // snapshot
  std::vector<std::string> controllers;         // report
  std::vector<double> times_s;                  // snapshot
  render::CameraPreset camera = render::CameraPreset::kIso;
  int width_px = 1280, height_px = 720;         // snapshot
  std::optional<std::filesystem::path> out;
};

// The flags both take, then those of one (snapshot: --controller, --t, --size; report:
// --controllers).
void add_picture_flags(FlagSet& flags, bool snapshot);
PictureOptions picture_options(const Flags& f, bool snapshot);

// The output folder must be makeable before anything runs: a bad --out costs no simulation.
void check_out(const std::filesystem::path& dir);

}  // namespace auvtune::app
