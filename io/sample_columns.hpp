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
  std::string name;
  const char* unit;  // SI, or deg where people read angles
  double (*value)(const ControlSample& s, int arg);
  bool integer;  // written as a whole number (contact 0/1, segment)
  bool in_csv;   // one of the CSV's columns (the CSV keeps Euler angles, not the quaternion)
  bool in_batch;  // one of the state batch's columns (the batch carries its segment once)
  int arg = 0;   // passed to value: the thruster's index of a thrust column
  double read(const ControlSample& s) const { return value(s, arg); }
};

// MODEL.md's columns, in order: the CSV's columns are the in_csv ones, in this order.
const std::vector<SampleColumn>& sample_columns();
// Those, then the columns of each PLANT.md part that is on (PLANT.md 5, 6; issue 12): measured
// phi_m theta_m psi_m p_m q_m r_m (sensors), thrust f1..fn with the demanded and achieved torque
// (thrusters), the disturbance torque, the current. All off: exactly sample_columns().
std::vector<SampleColumn> sample_columns(const PlantConfig& plant);

// "t,x,y,...,contact": the CSV header, the in_csv names joined.
const std::string& csv_header();
std::string csv_header(const std::vector<SampleColumn>& columns);

}  // namespace auvtune::io
