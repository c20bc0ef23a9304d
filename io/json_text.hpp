// The one way the project reads JSON text: files (config, scenarios, sweep specs, stored
// results), request bodies and WebSocket messages all go through parse_json.
//
// Why not Json::parse directly: nlohmann's parser is iterative, but copying, comparing and
// printing a value recurse, so a body of 100,000 nested arrays (200 KB) parsed fine and then
// overflowed the stack (issue 10). Nesting is limited while parsing, before any value exists,
// and a key given twice in one object is refused instead of the last one silently winning.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "config_json.hpp"

namespace auvtune::io {

// No message, file or body of this project nests deeper than a handful of levels.
constexpr int kMaxJsonDepth = 64;

class JsonTextError : public std::runtime_error {
 public:
  enum class Kind {
    kSyntax,        // not JSON (nlohmann's message, with line and column)
    kTooDeep,       // nests deeper than the limit
    kDuplicateKey,  // a key appears twice in one object
    kNotFinite,     // a numeral beyond double's range (1e400): valid text, no finite value
  };
  JsonTextError(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

// Throws JsonTextError; the message says what is wrong and, for the limit, names it.
Json parse_json(std::string_view text, int max_depth = kMaxJsonDepth);

// The whole file through parse_json; std::nullopt if it cannot be opened.
std::optional<Json> parse_json_file(const std::filesystem::path& path, int max_depth = kMaxJsonDepth);

}  // namespace auvtune::io
