// A state batch as the WebSocket sends it (PROTOCOL.md "state"): one array per column.
#pragma once

#include <memory>
#include <string>

#include "io/sample_columns.hpp"
#include "live_sim.hpp"

namespace auvtune::server {

// Keeps every n-th sample (n = the client's decimation) by its place on the run's time grid.
std::shared_ptr<const std::string> batch_text(const StateBatch& b, int n);

// [{"name", "unit"}, ...]: the batch's columns, in hello and the plant event, so the dashboard
// reads the same table. They follow the live plant (io::sample_columns(plant)).
Json batch_columns_json(const std::vector<io::SampleColumn>& columns);

}  // namespace auvtune::server
