#include "store_ids.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <random>

namespace auvtune::server {

std::string rfc3339(std::chrono::system_clock::time_point tp) {
  using namespace std::chrono;
  const auto secs = floor<seconds>(tp);
  const int us = static_cast<int>(duration_cast<microseconds>(tp - secs).count());  // [0, 1e6)
  const std::time_t t = system_clock::to_time_t(secs);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char date[40];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[64];
  std::snprintf(out, sizeof out, "%s.%06dZ", date, us);
  return out;
}

std::string now_rfc3339() { return rfc3339(std::chrono::system_clock::now()); }

std::string new_id(char prefix) {
  std::random_device rd;
  const uint64_t bits = (static_cast<uint64_t>(rd()) << 32) ^ rd();
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id(1, prefix);
  for (int i = 0; i < kIdHexDigits; ++i) id += kHex[(bits >> (4 * i)) & 0xf];
  return id;
}

bool looks_like_id(const std::string& s, char prefix) {
  if (s.size() != 1 + kIdHexDigits || s[0] != prefix) return false;
  return std::all_of(s.begin() + 1, s.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

io::Json string_or_null(const io::Json& obj, const char* key) {
  if (obj.is_object() && obj.contains(key) && obj[key].is_string()) return obj[key];
  return nullptr;
}

void lower_thread_priority(int delta) {
  // On Linux the nice value is per thread: PRIO_PROCESS with a thread id changes that thread.
  errno = 0;
  const int nice_now = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()));
  if (errno == 0)
    ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), std::min(19, nice_now + delta));
}

}  // namespace auvtune::server
