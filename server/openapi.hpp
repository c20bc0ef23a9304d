// The OpenAPI 3 document (server/openapi.json), compiled into the binary.
#pragma once

namespace auvtune::server {
const char* openapi_document();
}
