// What the experiment and sweep stores share: server-made ids and RFC 3339 timestamps.
#pragma once

#include <chrono>
#include <string>

#include "io/config_json.hpp"

namespace auvtune::server {

inline constexpr int kIdHexDigits = 12;

// RFC 3339 UTC with microseconds: sorts as text in time order, which is how folders recovered
// at start-up are put back in creation order.
std::string rfc3339(std::chrono::system_clock::time_point tp);
std::string now_rfc3339();

// prefix + 12 random hex digits. Random, not sequential: ids in URLs should not reveal how many
// exist or let a client guess a neighbour's. random_device reads the kernel's CSPRNG on Linux.
std::string new_id(char prefix);
// Only folders named like our ids are ours; anything else in the folder is left alone.
bool looks_like_id(const std::string& s, char prefix);

// obj[key] if obj is an object holding a string there, else null: fields of a status file that
// may be missing or damaged after a crash.
io::Json string_or_null(const io::Json& obj, const char* key);

// Lowers the calling thread's priority by `delta` nice levels (threads it creates inherit it):
// batch work must not steal CPU from the live simulation's real-time deadline.
void lower_thread_priority(int delta);

}  // namespace auvtune::server
