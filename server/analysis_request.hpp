// GET /api/analysis (PROTOCOL.md "Analysis"): the query read and checked whole before any work,
// and the analysis spec built from it and a snapshot of the live loop. No HTTP here: the route
// (routes/analysis_routes.cpp) decodes the query and sends the answers.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "live_sim.hpp"
#include "studies/analysis/analysis.hpp"

namespace auvtune::server {

struct AnalysisQuery {
  std::optional<engine::ControllerKind> controller;  // none: the live one
  bool estimates_live = true;                         // theta=live | frozen
  bool simulate = false;                              // sim=1: the response measured on the engine
  bool at_trim = false;                               // at=trim, else the live state
  std::optional<engine::Vec3> attitude_deg;           // the trim's (roll, pitch, yaw); none: level
  double speed_mps = 0.0;                             // the trim's surge speed
};

// The query's (key, value) pairs, percent-decoded. Throws engine::ConfigError naming the field
// with the valid values or range: an unknown key (naming the valid ones), a key given twice, a
// value out of range; nothing is run for a refused query.
AnalysisQuery parse_analysis_query(const std::vector<std::pair<std::string, std::string>>& pairs);

// The spec of the analysis the query asks for at the snapshot: the live config with the asked
// controller, at the live state with the setpoint it holds or at a trim. A faulted run's state
// is no operating point: the caller refuses at=live then (snap.fault).
studies::analysis::AnalysisSpec analysis_spec(const AnalysisQuery& q, const LoopSnapshot& snap);

// analyze() and to_json() of the spec, with what the server adds: the analysed controller's
// gains and the live run's time and controller at the snapshot. Throws engine::ConfigError
// with the field in the query's terms (an operating point that does not exist).
io::Json run_analysis(const AnalysisQuery& q, const LoopSnapshot& snap);

}  // namespace auvtune::server
