// The run CSV: one row per control sample, the in_csv columns of io/sample_columns.hpp with
// their header ("t,x,...,contact"); reals with 6 decimals, so the same run gives the same bytes.
#pragma once

#include <cstdio>
#include <string>

#include "simulation.hpp"

#include "io/engine_types.hpp"
#include "io/sample_columns.hpp"

namespace auvtune::io {


class CsvWriter {
 public:
  // Throws std::runtime_error if the file cannot be opened. The columns are MODEL.md's and those
  // of the plant's parts that are on (sample_columns(plant)).
  explicit CsvWriter(const std::string& path, const PlantConfig& plant = {});
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void write(const ControlSample& s);
  // Flushes and closes; false if any write failed (disk full, ...).
  bool close();

 private:
  std::FILE* file_ = nullptr;
  bool ok_ = true;
  std::vector<SampleColumn> columns_;  // the in_csv ones, in order
};

}  // namespace auvtune::io
