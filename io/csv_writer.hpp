// The run CSV: one row per control sample, header fixed by the engine issue.
#pragma once

#include <cstdio>
#include <string>

#include "simulation.hpp"

#include "io/engine_types.hpp"

namespace auvtune::io {

inline constexpr const char* kCsvHeader =
    "t,x,y,z,u,v,w,phi,theta,psi,p,q,r,tau_x,tau_y,tau_z,phi_d,theta_d,psi_d,err_deg,contact";

class CsvWriter {
 public:
  // Throws std::runtime_error if the file cannot be opened.
  explicit CsvWriter(const std::string& path);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void write(const ControlSample& s);
  // Flushes and closes; false if any write failed (disk full, ...).
  bool close();

 private:
  std::FILE* file_ = nullptr;
  bool ok_ = true;
};

}  // namespace auvtune::io
