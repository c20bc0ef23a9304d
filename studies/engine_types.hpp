// studies/ runs the engine many times: its types (Config, RunResult, ...) are named here
// without the engine:: prefix, in this layer only.
#pragma once

#include "config.hpp"

namespace auvtune::studies {
using namespace auvtune::engine;  // NOLINT(google-build-using-namespace): the layer below, whole
}  // namespace auvtune::studies
