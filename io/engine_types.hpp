// io/ reads and writes the engine's own types (Config, ControlSample, RunMetrics, ...): they are
// named here without the engine:: prefix, in this layer only.
#pragma once

#include "config.hpp"

namespace auvtune::io {
using namespace auvtune::engine;  // NOLINT(google-build-using-namespace): the layer below, whole
}  // namespace auvtune::io
