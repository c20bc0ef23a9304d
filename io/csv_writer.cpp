#include "csv_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "io/sample_columns.hpp"

namespace auvtune::io {

CsvWriter::CsvWriter(const std::string& path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  ok_ = std::fprintf(file_, "%s\n", csv_header().c_str()) > 0;
}

CsvWriter::~CsvWriter() { close(); }

void CsvWriter::write(const ControlSample& s) {
  // Fixed formats: the same run gives the same bytes (tests diff two runs).
  // The CSV's columns, picked from the table once rather than at every row.
  static const std::vector<const SampleColumn*> csv_columns = [] {
    std::vector<const SampleColumn*> cols;
    for (const auto& c : sample_columns())
      if (c.in_csv) cols.push_back(&c);
    return cols;
  }();
  char row[1024];
  size_t n = 0;
  for (const SampleColumn* col : csv_columns) {
    const SampleColumn& c = *col;
    const double v = c.value(s);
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
