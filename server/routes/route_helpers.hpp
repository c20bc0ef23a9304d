// What the route files share: the handler's types and the common answers.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "http/body.hpp"
#include "http/responses.hpp"
#include "server_impl.hpp"

namespace auvtune::server::routes {

using S = std::shared_ptr<HttpSessionBase>;
using P = PathParams;

inline void ok(const S& s, const Request& req, const Json& j, http::status st = http::status::ok) {
  s->send(json_response(st, j, req.version(), req.keep_alive()));
}

inline void err(const S& s, const Request& req, http::status st, const std::string& code, const std::string& msg,
                const std::string& field = "") {
  s->send(json_response(st, error_json(code, msg, field), req.version(), req.keep_alive()));
}

// A bad request the stores refused: 422 naming the field, without the "config error: " prefix.
Response invalid(const engine::ConfigError& e, unsigned version, bool keep_alive);

// A CSV file of a stored result, streamed; it can vanish under a concurrent delete (404 then).
http::message_generator csv_or_404(const std::optional<std::filesystem::path>& path, const std::string& missing,
                                   unsigned version, bool keep_alive);

}  // namespace auvtune::server::routes
