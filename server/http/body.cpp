#include "http/body.hpp"

#include "http/responses.hpp"
#include "io/json_text.hpp"

namespace auvtune::server {

// Parses a JSON body (empty means null: no body); answers 400 itself and returns nullopt on
// failure. A literal `null` is not "no body": every body this server reads is an object.
std::optional<Json> body_of(const std::shared_ptr<HttpSessionBase>& s, const Request& req) {
  if (req.body().empty()) return Json(nullptr);
  try {
    Json j = io::parse_json(req.body());
    if (j.is_null()) {
      s->send(json_response(http::status::bad_request,
                            error_json("malformed", "the body is null; valid: a JSON object, or no body where none is needed", ""),
                            req.version(), req.keep_alive()));
      return std::nullopt;
    }
    return j;
  } catch (const io::JsonTextError& e) {
    // A numeral beyond double's range is valid JSON text with a non-finite value: 422, as for
    // any value out of range. Anything else is not a body this server reads: 400.
    const bool not_finite = e.kind() == io::JsonTextError::Kind::kNotFinite;
    s->send(json_response(not_finite ? http::status::unprocessable_entity : http::status::bad_request,
                          error_json(not_finite ? "invalid" : "malformed",
                                     std::string(not_finite ? "" : "the body is not JSON this server reads: ") +
                                         e.what(),
                                     ""),
                          req.version(), req.keep_alive()));
    return std::nullopt;
  }
}

}  // namespace auvtune::server
