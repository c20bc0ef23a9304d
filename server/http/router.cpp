#include "http/router.hpp"

#include <sstream>

namespace auvtune::server {
namespace {

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '/');)
    if (!p.empty()) parts.push_back(p);
  return parts;
}

}  // namespace

void Router::add(http::verb method, std::string pattern, Handler handler) {
  Route r{method, pattern, split_path(pattern), std::move(handler)};
  routes_.push_back(std::move(r));
}

Router::Match Router::match(http::verb method, const std::string& path) const {
  const std::vector<std::string> parts = split_path(path);
  Match out;
  for (const auto& r : routes_) {
    if (r.parts.size() != parts.size()) continue;
    PathParams params;
    bool same = true;
    for (size_t i = 0; i < parts.size() && same; ++i) {
      if (r.parts[i].front() == '{') params[r.parts[i].substr(1, r.parts[i].size() - 2)] = parts[i];
      else same = r.parts[i] == parts[i];
    }
    if (!same) continue;
    if (r.method != method) {
      out.allow += (out.allow.empty() ? "" : ", ") + std::string(http::to_string(r.method));
      continue;
    }
    out.handler = &r.handler;
    out.params = std::move(params);
    return out;
  }
  return out;
}

}  // namespace auvtune::server
