// An append-only file of JSON lines that survives a kill -9: the file of a sweep's runs and of a
// tune's evaluations. A line is one write(2) on an O_APPEND descriptor and counts only when it is
// whole (its newline written), so a crash can lose a line, never fake one; a rewrite goes through
// a temporary file, fsync and rename (io/atomic_file.hpp). A lock file beside it (".NAME.lock",
// flock) keeps a second process out.
#pragma once

#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace auvtune::studies {

struct LinesRead {
  std::vector<std::string> lines;  // the whole lines, without their newlines
  bool torn = false;               // the file ended in a line without its newline (dropped)
};
// Reads `path` without locking it; a missing file has no lines.
LinesRead read_lines(const std::filesystem::path& path);

class LineLog {
 public:
  // Locks `path` (std::runtime_error if another process holds it) and opens it for appending,
  // creating it.
  explicit LineLog(std::filesystem::path path);
  ~LineLog();
  LineLog(const LineLog&) = delete;
  LineLog& operator=(const LineLog&) = delete;

  // Thread-safe: appends `line` and its newline in one write; durable within about a second
  // (an fsync per line would cost more than a short run). std::runtime_error on a write error.
  void append(const std::string& line);
  // Replaces the whole file with `text` atomically, then appends after it.
  void rewrite(const std::string& text);
  const std::filesystem::path& path() const { return path_; }

 private:
  void open_for_append();
  std::filesystem::path path_;
  int fd_ = -1, lock_fd_ = -1;
  std::mutex mu_;
  std::chrono::steady_clock::time_point last_sync_;
};

}  // namespace auvtune::studies
