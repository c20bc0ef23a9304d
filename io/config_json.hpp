// The one place where configuration is read from JSON and validated (STYLE.md 5 and 8): a
// schema visitor gives every field its key, unit and valid range, and both the writer (the
// resolved config) and the reader (with unknown-key, type, finiteness and range checks) walk it.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "config.hpp"

#include "io/engine_types.hpp"

namespace auvtune::io {

using Json = nlohmann::ordered_json;

// The resolved config. I-hat and Theta_max, which follow the vehicle unless set (MODEL.md), are
// written with the numbers that run and a key saying which: controllers.pid.inertia_estimate_from
// and controllers.adaptive.theta_max_from, "vehicle" or "explicit". A value marked "vehicle" that
// is not the vehicle's (a Config built in code) is written as "explicit".
Json to_json(const Config& c);
// Throws ConfigError naming the first bad field. "_from": "vehicle" takes the value from the
// vehicle (numbers beside it must be the vehicle's); numbers without a "_from" key are explicit.
Config config_from_json(const Json& j);
// Reads one controller's gain object ("pid" or "adaptive" shape) on top of `base`, all or nothing.
// The gains API's object has no "_from" keys; an I-hat (Theta_max) that differs from base's
// becomes explicit, the same numbers leave it following the vehicle.
PidGains pid_gains_from_json(const Json& j, const PidGains& base, const std::string& path);
AdaptiveGains adaptive_gains_from_json(const Json& j, const AdaptiveGains& base,
                                       const std::string& path);
Json to_json(const PidGains& g);
Json to_json(const AdaptiveGains& g);
// The plant block (PLANT.md) on top of `base`, all or nothing: the live PUT /api/plant. Lists
// (pulses, waves, thrusters) are replaced whole. buoyancy_N given without buoyancy_from becomes
// explicit; buoyancy_from = vehicle takes the vehicle's weight. Cross-field checks included.
PlantConfig plant_from_json(const Json& j, const PlantConfig& base, const VehicleConfig& vehicle,
                            const std::string& path);
Json to_json(const PlantConfig& p);

// A schedule (list of rows) and its smoothing, read with the same schema and checks as the
// scenario's (`path` prefixes the field names in errors).
std::vector<ScheduleRow> schedule_from_json(const Json& j, const std::string& path);
SmoothingConfig smoothing_from_json(const Json& j, const SmoothingConfig& base,
                                    const std::string& path);
// One row on top of `base` (keys left out keep their value).
ScheduleRow schedule_row_from_json(const Json& j, const ScheduleRow& base, const std::string& path);
Json to_json(const std::vector<ScheduleRow>& rows);
Json to_json(const SmoothingConfig& s);
// Row order: the first row at 0, strictly increasing; smoothing no longer than a segment
// (the last one ends at end_s).
void validate_schedule(const std::vector<ScheduleRow>& rows, const SmoothingConfig& smoothing,
                       double end_s, const std::string& path);

// The rank of a thruster layout's configuration matrix and the wrench directions [X, Y, Z, K, M, N]
// it cannot produce (PLANT.md 6): {"thrusters", "rank", "unreachable": [[6 numbers], ...]}. The
// resolved config carries it as plant.actuators.allocation.
Json allocation_json(const std::vector<Thruster>& thrusters);

// Cross-field checks that no single field can make (schedule order, rates, start inside tank).
void validate(const Config& c);
// The plant's own: unit thruster directions, min_N < max_N, pulses that end after they start.
void validate_plant(const PlantConfig& p, const std::string& path = "plant");

// Deep-merges `patch` into `base`. Every key of the patch must already exist in base (the
// defaults are the schema); arrays and scalars are replaced. `origin` names the source in errors.
void merge_checked(Json& base, const Json& patch, const std::string& origin,
                   const std::string& path = "");

// "a.b[2]" and "a.b.2" name the same field; this gives the dotted spelling.
std::string normalize_config_path(const std::string& path);
// True when one (normalised) path is the other or lies under it, on segment boundaries.
bool config_paths_overlap(const std::string& a, const std::string& b);
// A JSON file's document, or nothing when it cannot be read or parsed (a torn write).
std::optional<Json> read_json_file(const std::filesystem::path& path);

// Applies one "a.b.c=VALUE" override. VALUE is JSON; a bare word is taken as a string. The
// document stays in step: setting I-hat or Theta_max (without its "_from" key) makes it explicit,
// and those still marked "vehicle" take the document's vehicle's values after every override.
void apply_set(Json& doc, const std::string& assignment);

struct LoadRequest {
  std::string config_dir;             // holds vehicle.json, controllers.json, ... scenarios/
  std::string scenario = "paper-table4";  // a name under scenarios/, or a path to a file
  std::vector<std::string> sets;      // --set overrides, applied last, in order
  // Names under scenarios/ only, never a path: for servers, which must not open a file that a
  // client names.
  bool names_only = false;
};

// The stems of config_dir/scenarios/*.json, sorted (empty if there is no such folder).
std::vector<std::string> scenario_names(const std::string& config_dir);

// Defaults <- config/{vehicle,controllers,tank,physics}.json <- scenario file <- --set; a layer
// that gives I-hat or Theta_max sets it, as apply_set does.
Json load_config_json(const LoadRequest& req);
Config load_config(const LoadRequest& req);

// The config folder when no --config-dir is given: AUVTUNE_CONFIG_DIR, else the install's or
// the build tree's (io/data_dirs.hpp); throws ConfigError when there is none.
std::string default_config_dir();

}  // namespace auvtune::io
