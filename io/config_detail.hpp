// Shared by the schema (config_json.cpp) and the file layer (config_files.cpp); not for use
// outside io/.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "io/config_json.hpp"

namespace auvtune::io::detail {

std::string show(const Json& v);  // at most 60 characters
std::string fmt_num(double x);     // "%.12g"
[[noreturn]] void fail(const std::string& field, const std::string& what);
std::string join(const std::string& path, const std::string& key);
// "unknown key PATH.KEY [in ORIGIN] (did you mean PATH.BEST?)" or the valid keys.
[[noreturn]] void fail_unknown_key(const std::string& path, const std::string& key,
                                   const std::vector<std::string>& known, const std::string& origin);
// Keeps the vehicle-following values (Î, Θ_max) of a document in step after `value` was written
// at `path`.
void settle_vehicle_defaults(Json& doc, const std::string& path, const Json& value);
// A config file through the one JSON reader; ConfigError naming the file.
Json parse_file(const std::filesystem::path& file);

}  // namespace auvtune::io::detail
