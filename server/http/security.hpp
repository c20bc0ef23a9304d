// Who may talk to the server: the token, Host names, Origins, and the pieces of a request they
// are read from (query, cookies). Constant-time comparison for the token.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "http/beast.hpp"

namespace auvtune::server {

// `bytes` random bytes from /dev/urandom as hex.
std::string random_hex(size_t bytes);
bool constant_time_equal(const std::string& a, const std::string& b);
bool is_loopback_host(const std::string& h);
// "host:port", "[v6]:port" or "host" -> host; anything else comes back whole (and fails the
// allowlist).
std::string host_of(std::string_view hostport);
// The value of one query parameter, or nullopt.
std::optional<std::string> query_param(const std::string& target, const std::string& name);
// Every (key, value) of the target's query in order, percent-decoded ('+' is a space, as
// browsers' forms and URLSearchParams write it); nullopt for a bad escape ("%zz", "%4").
std::optional<std::vector<std::pair<std::string, std::string>>> decode_query(const std::string& target);
// The target without one query parameter: "/x?token=T&a=1" -> "/x?a=1", "/?token=T" -> "/".
std::string without_query_param(const std::string& target, const std::string& name);
// The value of one cookie of the request's Cookie headers, or nullopt.
std::optional<std::string> cookie_value(const Request& req, const std::string& name);

}  // namespace auvtune::server
