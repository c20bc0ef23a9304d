// The columns of a control sample (STYLE.md 11): name, unit and how to read it, in one table
// that the CSV, the WebSocket state batches, the live `sample` document and the dashboard (its
// list comes in hello) all read. Adding a column is one line here.
#pragma once

#include <string>
#include <vector>

#include "simulation.hpp"

#include "io/engine_types.hpp"

namespace auvtune::io {

struct SampleColumn {
  const char* name;
  const char* unit;  // SI, or deg where people read angles
  double (*value)(const ControlSample& s);
  bool integer;  // written as a whole number (contact 0/1, segment)
  bool in_csv;   // one of the CSV's columns (the CSV keeps Euler angles, not the quaternion)
  bool in_batch;  // one of the state batch's columns (the batch carries its segment once)
};

// In order: the CSV's columns are the in_csv ones, in this order.
const std::vector<SampleColumn>& sample_columns();

// "t,x,y,...,contact": the CSV header, the in_csv names joined.
const std::string& csv_header();

}  // namespace auvtune::io
