// Every answer's shape: the JSON error document, the security headers, string and file bodies,
// and what an exception out of a handler becomes (a full disk is 507, a read-only one 503).
#pragma once

#include <exception>
#include <filesystem>
#include <optional>
#include <string>

#include "http/beast.hpp"

namespace auvtune::server {

struct ErrorBody {
  http::status status;
  std::string code, message, field;
};

// Messages quote what clients sent (a Host header, a path), which need not be UTF-8: bad bytes
// are replaced instead of letting the serialiser throw.
std::string dump(const Json& j);
// {"error": {"code", "message", "field" (null when empty)}}.
Json error_json(const std::string& code, const std::string& message, const std::string& field);

template <class Body>
void secure_headers(http::response<Body>& res) {
  res.set(http::field::server, "auvtune");
  res.set("X-Content-Type-Options", "nosniff");
  res.set("X-Frame-Options", "DENY");
  res.set("Content-Security-Policy", kCsp);
  res.set(http::field::cache_control, "no-store");
}

Response text_response(http::status st, std::string body, const std::string& type, unsigned version,
                       bool keep_alive);
Response json_response(http::status st, const Json& j, unsigned version, bool keep_alive);
Response error_response(const ErrorBody& e, unsigned version, bool keep_alive);
// An exception out of a handler's work: 507 disk_full, 503 read_only, else 500 internal.
Response failure_response(const std::exception& e, unsigned version, bool keep_alive);
// A stored file, streamed from disk a buffer at a time; nullopt if it cannot be opened (it may
// have been deleted a moment ago).
std::optional<http::response<http::file_body>> file_response(const std::filesystem::path& path,
                                                             const std::string& type, unsigned version,
                                                             bool keep_alive);
std::string content_type_for(const std::filesystem::path& p);

}  // namespace auvtune::server
