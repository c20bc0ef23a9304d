// The readers every study spec (sweeps, tunes) shares: one message shape for every refusal,
// "spec error: FIELD what; valid: ...", with the field named as a path into the spec (STYLE.md 8).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "io/config_json.hpp"

#include "studies/engine_types.hpp"

namespace auvtune::studies {

using io::Json;

// A value as a message shows it: compact JSON, cut at 60 characters.
std::string show(const Json& v);
[[noreturn]] void fail(const std::string& field, const std::string& what);
// An engine message (its config reader, --set) about a spec field: says so, drops "--set".
ConfigError rephrase(const ConfigError& e, const std::string& field, const std::string& context);
// The same error with `prefix.` in front of its field, in the field and in the message (a block
// read by another spec's reader, such as a tune's Monte-Carlo block in the sweep spec's syntax).
ConfigError prefixed(const ConfigError& e, const std::string& prefix);
// Refuses keys not in `keys`, with the nearest valid key suggested.
void check_keys(const Json& obj, const std::string& path, std::initializer_list<const char*> keys);
void check_keys(const Json& obj, const std::string& path, const std::vector<const char*>& keys);
std::string join_index(const std::string& path, size_t i);
double read_finite(const Json& v, const std::string& field);
// A whole number in [lo, hi]; a negative one is named as such.
uint64_t read_count(const Json& v, const std::string& field, uint64_t lo, uint64_t hi);
// A string of 1 to 200 characters at spec[key], or `dflt` when absent.
std::string read_string(const Json& spec, const char* key, const std::string& dflt);
bool read_bool(const Json& v, const std::string& field);
uint64_t checked_mul(uint64_t a, uint64_t b);  // saturates at 2^64 - 1

// A scenario as io::load_config_json takes it: a name, or a path (a relative one from spec_dir).
std::string resolve_scenario(const std::string& scenario, const std::string& spec_dir,
                             bool names_only);
// The resolved config document a spec's runs start from: defaults <- config files <- scenario
// <- controller. A scenario error names the spec's `field` (not the CLI's --scenario); a
// relative scenario path is taken from spec_dir.
Json scenario_base_doc(const std::string& scenario, const std::string& field,
                       const std::string& config_dir, const std::string& spec_dir, bool names_only);

}  // namespace auvtune::studies
