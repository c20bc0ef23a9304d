// The engine's version as reports and the server state it: the project version and the git
// commit the build was configured from ("0.1.0 (git 1a2b3c4)"; "unknown" outside a clone).
#pragma once

namespace auvtune::engine {

const char* engine_version();

}  // namespace auvtune::engine
