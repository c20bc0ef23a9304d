// An experiment request (PROTOCOL.md "Experiments") read and validated whole before anything is
// written: the scenario by name from the config folder's listing, the controller, the
// overrides as `auvtune run --set`, the time-series rate, and the server's limits.
#pragma once

#include <string>

#include "experiment_store.hpp"
#include "io/config_json.hpp"

namespace auvtune::server {

struct ExperimentRequest {
  std::string request_text;  // the body, as request.json holds it (formatted after validation)
  std::string scenario;
  engine::Config cfg;
  long every = 1;           // a CSV row every `every` control samples
  double rate_hz = 0.0;     // the resulting time-series rate
  double csv_bytes = 0.0;   // the most the CSV can take (ExperimentLimits::kCsvRowBytes a row)
  double mcap_bytes = 0.0;  // and run.mcap (kMcapRowBytes a row and kMcapFixedBytes)
};

// Throws engine::ConfigError naming the field (see ExperimentStore::submit).
ExperimentRequest prepare_experiment(const io::Json& body, const std::string& config_dir,
                                     const ExperimentLimits& limits);

// "%.12g", as the messages print numbers.
std::string fmt_num(double x);
// A ConfigError "config error: FIELD WHAT" naming `field`.
[[noreturn]] void request_error(const std::string& field, const std::string& what);

}  // namespace auvtune::server
