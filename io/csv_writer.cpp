#include "csv_writer.hpp"

#include <cerrno>
#include <cstring>
#include <numbers>
#include <stdexcept>

namespace auvtune::io {

CsvWriter::CsvWriter(const std::string& path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  ok_ = std::fprintf(file_, "%s\n", kCsvHeader) > 0;
}

CsvWriter::~CsvWriter() { close(); }

void CsvWriter::write(const ControlSample& s) {
  constexpr double deg = 180.0 / std::numbers::pi;
  const Vec3 e = s.euler_rad * deg, ed = s.euler_d_rad * deg;
  // Fixed formats: the same run gives the same bytes (tests diff two runs).
  const int n = std::fprintf(
      file_,
      "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,"
      "%.6f,%.6f,%d\n",
      s.t_s, s.x.p_N_m.x(), s.x.p_N_m.y(), s.x.p_N_m.z(), s.x.v_B_mps.x(), s.x.v_B_mps.y(),
      s.x.v_B_mps.z(), e.x(), e.y(), e.z(), s.x.w_B_radps.x(), s.x.w_B_radps.y(),
      s.x.w_B_radps.z(), s.tau_B_Nm.x(), s.tau_B_Nm.y(), s.tau_B_Nm.z(), ed.x(), ed.y(), ed.z(),
      s.err_rad * deg, s.contact ? 1 : 0);
  ok_ = ok_ && n > 0;
}

bool CsvWriter::close() {
  if (!file_) return ok_;
  ok_ = (std::fclose(file_) == 0) && ok_;
  file_ = nullptr;
  return ok_;
}

}  // namespace auvtune::io
