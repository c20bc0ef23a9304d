#include "routes/route_helpers.hpp"

namespace auvtune::server::routes {

Response invalid(const engine::ConfigError& e, unsigned version, bool keep_alive) {
  std::string msg = e.what();
  if (msg.rfind("config error: ", 0) == 0) msg = msg.substr(14);
  return json_response(http::status::unprocessable_entity, error_json("invalid", msg, e.field()), version,
                       keep_alive);
}

http::message_generator csv_or_404(const std::optional<std::filesystem::path>& path, const std::string& missing,
                                   unsigned version, bool keep_alive) {
  if (path) {
    if (auto res = file_response(*path, "text/csv; charset=utf-8", version, keep_alive)) return std::move(*res);
  }
  return json_response(http::status::not_found, error_json("not_found", missing, "id"), version, keep_alive);
}

}  // namespace auvtune::server::routes
