#include "line_log.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"

namespace auvtune::studies {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail_errno(const std::string& what, const fs::path& p) {
  throw std::runtime_error(what + " " + p.string() + ": " + std::strerror(errno));
}

}  // namespace

LinesRead read_lines(const fs::path& path) {
  LinesRead out;
  std::ifstream in(path, std::ios::binary);
  if (!in) return out;
  std::ostringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  size_t start = 0;
  while (start < text.size()) {
    const size_t nl = text.find('\n', start);
    if (nl == std::string::npos) {  // torn: the write that would have ended it never did
      out.torn = true;
      break;
    }
    out.lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  return out;
}

LineLog::LineLog(fs::path path) : path_(std::move(path)) {
  std::string lock_name = ".";  // appended: GCC 12 warns falsely (-Wrestrict) on "." + s
  lock_name.append(path_.filename().string()).append(".lock");
  const fs::path lock = path_.parent_path() / lock_name;
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) fail_errno("cannot open", lock);
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(lock_fd_);
    if (err == EWOULDBLOCK)
      throw std::runtime_error(path_.string() + " is being written by another auvtune process");
    errno = err;
    fail_errno("cannot lock", lock);
  }
  last_sync_ = std::chrono::steady_clock::now();
  try {
    open_for_append();
  } catch (...) {
    ::close(lock_fd_);
    throw;
  }
}

LineLog::~LineLog() {
  if (fd_ >= 0) {
    ::fdatasync(fd_);
    ::close(fd_);
  }
  ::close(lock_fd_);  // releases the lock
}

void LineLog::open_for_append() {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) fail_errno("cannot open", path_);
}

void LineLog::append(const std::string& line_in) {
  const std::string line = line_in + "\n";
  std::lock_guard lk(mu_);
  // One write(2) of the whole line: O_APPEND puts it at the end as a unit; a short write (disk
  // full) leaves a torn line that the next open drops.
  const ssize_t n = ::write(fd_, line.data(), line.size());
  if (n != static_cast<ssize_t>(line.size())) {
    if (n >= 0) errno = ENOSPC;
    fail_errno("cannot append to", path_);
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - last_sync_ > std::chrono::seconds(1)) {
    ::fdatasync(fd_);
    last_sync_ = now;
  }
}

void LineLog::rewrite(const std::string& text) {
  std::lock_guard lk(mu_);
  io::write_file_atomic(path_, text);
  // The descriptor still names the old, replaced file: append to the new one.
  ::close(fd_);
  fd_ = -1;
  open_for_append();
}

}  // namespace auvtune::studies
