// Runs a list of sweep indices on a pool of threads. Each run is independent (its own Simulation,
// config and Bullet world), so the pool only hands out indices and serialises the appends.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include "results.hpp"

#include "studies/engine_types.hpp"

namespace auvtune::studies::sweep {

struct Progress {
  uint64_t done = 0;   // runs finished in this call
  uint64_t total = 0;  // runs this call has to do
  double elapsed_s = 0.0;
};

struct ExecuteOptions {
  int jobs = 0;                                      // threads; 0: usable_cores()
  std::function<void(const Progress&)> on_progress;  // from the calling thread, every interval
  double progress_interval_s = 0.5;
  // Set by another thread to stop early (the server shutting down): no new run starts, the
  // running ones are abandoned at their next control sample (no record; a rerun redoes them),
  // and execute() returns. Null: never.
  const std::atomic<bool>* cancel = nullptr;
};

// The cores this process may run on (its affinity mask, which is what a Slurm step or taskset
// grants), at least 1.
int usable_cores();

// Runs every index of `todo`, appending each record to `out` as it ends. Returns once all are
// done (or cancelled); if an append fails, stops handing out runs and rethrows that error after the threads end.
void execute(const SweepSpec& spec, const std::vector<uint64_t>& todo, ResultsFile& out,
             const std::filesystem::path& timeseries_dir, const ExecuteOptions& options);

}  // namespace auvtune::studies::sweep
