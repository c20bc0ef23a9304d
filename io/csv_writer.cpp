#include "csv_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "io/sample_columns.hpp"

namespace auvtune::io {

CsvWriter::CsvWriter(const std::string& path, const PlantConfig& plant) {
  // The CSV's columns, picked from the table once rather than at every row.
  for (auto& c : sample_columns(plant))
    if (c.in_csv) columns_.push_back(std::move(c));
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  ok_ = std::fprintf(file_, "%s\n", csv_header(columns_).c_str()) > 0;
}

CsvWriter::~CsvWriter() { close(); }

void CsvWriter::write(const ControlSample& s) {
  // Fixed formats: the same run gives the same bytes (tests diff two runs).
  char row[4096];
  size_t n = 0;
  for (const SampleColumn& c : columns_) {
    const double v = c.read(s);
    const int k = c.integer ? std::snprintf(row + n, sizeof row - n, "%s%d", n ? "," : "", static_cast<int>(v))
                            : std::snprintf(row + n, sizeof row - n, "%s%.6f", n ? "," : "", v);
    if (k < 0 || static_cast<size_t>(k) >= sizeof row - n - 1) {
      ok_ = false;  // a value of over 300 digits: not a number this engine makes
      return;
    }
    n += static_cast<size_t>(k);
  }
  row[n++] = '\n';
  ok_ = ok_ && std::fwrite(row, 1, n, file_) == n;
}

bool CsvWriter::close() {
  if (!file_) return ok_;
  ok_ = (std::fclose(file_) == 0) && ok_;
  file_ = nullptr;
  return ok_;
}

}  // namespace auvtune::io
