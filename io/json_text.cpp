#include "json_text.hpp"

#include <fstream>
#include <sstream>
#include <unordered_set>
#include <vector>

namespace auvtune::io {

Json parse_json(std::string_view text, int max_depth) {
  // One set of keys per object still open; arrays open no set.
  std::vector<std::unordered_set<std::string>> keys;
  const auto check = [&](int depth, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        // depth counts the containers already open around this one: the top level is 0.
        if (depth >= max_depth) {
          throw JsonTextError(JsonTextError::Kind::kTooDeep,
                              "the JSON nests deeper than " + std::to_string(max_depth) +
                                  " levels; valid: at most " + std::to_string(max_depth));
        }
        if (event == Json::parse_event_t::object_start) keys.emplace_back();
        break;
      case Json::parse_event_t::object_end:
        keys.pop_back();
        break;
      case Json::parse_event_t::key:
        if (!keys.back().insert(parsed.get<std::string>()).second) {
          throw JsonTextError(JsonTextError::Kind::kDuplicateKey,
                              "the key " + parsed.dump(-1, ' ', false, Json::error_handler_t::replace) +
                                  " appears twice in one object; valid: each key once");
        }
        break;
      default:
        break;
    }
    return true;
  };
  // nlohmann's lexer takes a NUL byte for the end of the input and would ignore what follows;
  // a NUL is never JSON (not even inside a string, where control characters must be escaped).
  if (const auto nul = text.find('\0'); nul != std::string_view::npos) {
    throw JsonTextError(JsonTextError::Kind::kSyntax,
                        "a NUL byte at offset " + std::to_string(nul) + "; valid: JSON text, which has none");
  }
  try {
    return Json::parse(text.begin(), text.end(), check);
  } catch (const Json::out_of_range&) {
    throw JsonTextError(JsonTextError::Kind::kNotFinite,
                        "a number is beyond double's range, so not finite; valid: a finite number");
  } catch (const Json::exception& e) {
    throw JsonTextError(JsonTextError::Kind::kSyntax, e.what());
  }
}

std::optional<Json> parse_json_file(const std::filesystem::path& path, int max_depth) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return parse_json(text.str(), max_depth);
}

}  // namespace auvtune::io
