// A request's JSON body, read by the one depth-limited reader (io/json_text).
#pragma once

#include <memory>
#include <optional>

#include "http/session_base.hpp"

namespace auvtune::server {

// The parsed body; an empty body is null (no body). On anything else that is not a JSON object
// or array it answers 400 (422 for a number beyond double's range) itself and returns nullopt.
std::optional<Json> body_of(const std::shared_ptr<HttpSessionBase>& s, const Request& req);

}  // namespace auvtune::server
