// The sweeps draw from the engine's portable generator (engine/splitmix64.hpp), so that a run's
// model-error draws and the plant's sensor noise come from one definition of SplitMix64.
#pragma once

#include "splitmix64.hpp"

#include "studies/engine_types.hpp"

namespace auvtune::studies::sweep {
using engine::kSplitMixGamma;
using engine::splitmix64_at;
using engine::splitmix64_mix;
using engine::SplitMix64;
}  // namespace auvtune::studies::sweep
