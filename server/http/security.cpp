#include "http/security.hpp"

#include <random>
#include <sstream>

namespace auvtune::server {

std::string random_hex(size_t bytes) {
  std::random_device rd;  // /dev/urandom on Linux
  std::string out;
  static const char* hex = "0123456789abcdef";
  for (size_t i = 0; i < bytes; ++i) {
    const unsigned b = rd() & 0xff;
    out += hex[b >> 4];
    out += hex[b & 15];
  }
  return out;
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  unsigned diff = a.size() ^ b.size();
  for (size_t i = 0; i < std::max(a.size(), b.size()); ++i)
    diff |= static_cast<unsigned char>(i < a.size() ? a[i] : 0) ^
            static_cast<unsigned char>(i < b.size() ? b[i] : 0);
  return diff == 0;
}

bool is_loopback_host(const std::string& h) {
  if (h == "localhost" || h == "::1" || h == "[::1]") return true;
  boost::system::error_code ec;
  const auto a = asio::ip::make_address(h, ec);
  return !ec && a.is_loopback();
}

// "host:port", "[v6]:port" or "host" -> host (brackets kept off).
// Anything that is not exactly host[:digits] or [v6][:digits] comes back whole, and so fails
// the allowlist.
std::string host_of(std::string_view hostport) {
  const std::string s(hostport);
  auto port_ok = [](const std::string& p) {
    return !p.empty() && p.size() <= 5 && std::all_of(p.begin(), p.end(), ::isdigit);
  };
  if (!s.empty() && s[0] == '[') {
    const auto end = s.find(']');
    if (end == std::string::npos) return s;
    const std::string rest = s.substr(end + 1);
    if (rest.empty() || (rest[0] == ':' && port_ok(rest.substr(1)))) return s.substr(1, end - 1);
    return s;
  }
  const auto colon = s.rfind(':');
  if (colon == std::string::npos) return s;
  return port_ok(s.substr(colon + 1)) ? s.substr(0, colon) : s;
}

// The value of one query parameter, or nullopt.
std::optional<std::string> query_param(const std::string& target, const std::string& name) {
  const auto q = target.find('?');
  if (q == std::string::npos) return std::nullopt;
  std::stringstream ss(target.substr(q + 1));
  for (std::string kv; std::getline(ss, kv, '&');) {
    const auto eq = kv.find('=');
    if (kv.substr(0, eq) == name) return eq == std::string::npos ? "" : kv.substr(eq + 1);
  }
  return std::nullopt;
}

namespace {

std::optional<std::string> percent_decoded(const std::string& s) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      out += ' ';
    } else if (s[i] == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = hex(s[i + 1]), lo = hex(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      out += static_cast<char>(hi * 16 + lo);
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

}  // namespace

std::optional<std::vector<std::pair<std::string, std::string>>> decode_query(const std::string& target) {
  std::vector<std::pair<std::string, std::string>> out;
  const auto q = target.find('?');
  if (q == std::string::npos) return out;
  std::stringstream ss(target.substr(q + 1));
  for (std::string kv; std::getline(ss, kv, '&');) {
    if (kv.empty()) continue;  // "a=1&&b=2", a trailing "&"
    const auto eq = kv.find('=');
    auto key = percent_decoded(kv.substr(0, eq));
    auto value = percent_decoded(eq == std::string::npos ? "" : kv.substr(eq + 1));
    if (!key || !value) return std::nullopt;
    out.emplace_back(std::move(*key), std::move(*value));
  }
  return out;
}

// The query without one parameter: "/x?token=T&a=1" -> "/x?a=1", "/?token=T" -> "/".
std::string without_query_param(const std::string& target, const std::string& name) {
  const auto q = target.find('?');
  if (q == std::string::npos) return target;
  std::string kept;
  std::stringstream ss(target.substr(q + 1));
  for (std::string kv; std::getline(ss, kv, '&');)
    if (kv.substr(0, kv.find('=')) != name) kept += (kept.empty() ? "" : "&") + kv;
  return target.substr(0, q) + (kept.empty() ? "" : "?" + kept);
}

// The value of one cookie of the request's Cookie headers, or nullopt.
std::optional<std::string> cookie_value(const Request& req, const std::string& name) {
  for (auto it = req.find(http::field::cookie); it != req.end() && it->name() == http::field::cookie; ++it) {
    std::stringstream ss{std::string(it->value())};
    for (std::string kv; std::getline(ss, kv, ';');) {
      const auto b = kv.find_first_not_of(' ');
      if (b == std::string::npos) continue;
      const auto eq = kv.find('=', b);
      if (eq != std::string::npos && kv.substr(b, eq - b) == name) return kv.substr(eq + 1);
    }
  }
  return std::nullopt;
}

}  // namespace auvtune::server
