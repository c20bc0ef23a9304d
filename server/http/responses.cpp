#include "http/responses.hpp"

#include <cerrno>
#include <system_error>

namespace auvtune::server {

// Messages quote what clients sent (a Host header, a path), which need not be UTF-8: replace
// bad bytes instead of letting the serialiser throw.
std::string dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }


Json error_json(const std::string& code, const std::string& message, const std::string& field) {
  return {{"error", {{"code", code}, {"message", message},
                     {"field", field.empty() ? Json(nullptr) : Json(field)}}}};
}


Response text_response(http::status st, std::string body, const std::string& type, unsigned version,
                       bool keep_alive) {
  Response res{st, version};
  secure_headers(res);
  res.set(http::field::content_type, type);
  res.keep_alive(keep_alive);
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

Response json_response(http::status st, const Json& j, unsigned version, bool keep_alive) {
  return text_response(st, dump(j), "application/json", version, keep_alive);
}

// An exception out of a handler's work. A full or read-only disk is the server's state, not a
// bug: 507 and 503 with a message that says so, as for any other client-visible condition.
Response error_response(const ErrorBody& e, unsigned version, bool keep_alive) {
  return json_response(e.status, error_json(e.code, e.message, e.field), version, keep_alive);
}

Response failure_response(const std::exception& e, unsigned version, bool keep_alive) {
  if (const auto* se = dynamic_cast<const std::system_error*>(&e)) {
    const int err = se->code().value();
    if (se->code().category() == std::generic_category() || se->code().category() == std::system_category()) {
      if (err == ENOSPC || err == EDQUOT)
        return json_response(http::status::insufficient_storage,
                             error_json("disk_full", std::string("the data folder's disk is full: ") + e.what(), ""),
                             version, keep_alive);
      if (err == EROFS || err == EACCES || err == EPERM)
        return json_response(http::status::service_unavailable,
                             error_json("read_only",
                                        std::string("the data folder is read-only or not writable: ") + e.what(), ""),
                             version, keep_alive);
    }
  }
  return json_response(http::status::internal_server_error, error_json("internal", e.what(), ""), version,
                       keep_alive);
}

// A stored file, streamed from disk a buffer at a time (a result's CSV can be hundreds of MB);
// nullopt if it cannot be opened (it may have been deleted a moment ago).
std::optional<http::response<http::file_body>> file_response(const std::filesystem::path& path,
                                                             const std::string& type, unsigned version,
                                                             bool keep_alive) {
  beast::error_code ec;
  http::file_body::value_type file;
  file.open(path.c_str(), beast::file_mode::scan, ec);
  if (ec) return std::nullopt;
  http::response<http::file_body> res{http::status::ok, version};
  secure_headers(res);
  res.set(http::field::content_type, type);
  res.keep_alive(keep_alive);
  res.body() = std::move(file);
  res.prepare_payload();
  return res;
}

std::string content_type_for(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json" || e == ".map") return "application/json";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".png") return "image/png";
  if (e == ".ico") return "image/x-icon";
  if (e == ".woff2") return "font/woff2";
  if (e == ".txt") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

}  // namespace auvtune::server
