#include "atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace auvtune::io {
namespace fs = std::filesystem;
namespace {

// A std::system_error keeps errno, so a caller can tell a full disk from a read-only one.
[[noreturn]] void fail(const std::string& what, const fs::path& path, int err) {
  throw std::system_error(err, std::generic_category(), what + " " + path.string());
}

fs::path parent_or_dot(const fs::path& path) {
  const fs::path parent = path.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

// fsync, retried on EINTR (a signal must not turn a good write into an error).
int fsync_retry(int fd) {
  int rc;
  do {
    rc = ::fsync(fd);
  } while (rc != 0 && errno == EINTR);
  return rc;
}

void fsync_path(const fs::path& path, int flags, const char* what) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) fail(what, path, errno);
  if (fsync_retry(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail(what, path, err);
  }
  ::close(fd);
}

}  // namespace

void fsync_directory(const fs::path& dir) {
  fsync_path(dir, O_RDONLY | O_DIRECTORY, "cannot fsync directory");
}

void fsync_file(const fs::path& path) { fsync_path(path, O_RDONLY, "cannot fsync"); }

void write_file_atomic(const fs::path& path, std::string_view content, fs::perms perms) {
  const fs::path dir = parent_or_dot(path);
  // A dot name keeps temporaries out of casual listings; mkstemp makes the name unique, so two
  // writers of the same target never share a temporary.
  std::string leaf = ".";  // built by appending: GCC 12 warns falsely (-Wrestrict) on "." + s
  leaf += path.filename().string();
  leaf += ".tmp-XXXXXX";
  const std::string tmpl = (dir / leaf).string();
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  // O_CLOEXEC: a child the server forks must not inherit (and keep open) our half-written file.
  const int fd = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd < 0) fail("cannot create a temporary file for", path, errno);
  const fs::path tmp(name.data());

  auto abandon = [&](const char* what, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    fail(what, path, err);
  };
  // mkstemp creates 0600; set the wanted mode now, while the file is still empty.
  if (::fchmod(fd, static_cast<mode_t>(perms & fs::perms::mask)) != 0)
    abandon("cannot chmod", errno);
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      abandon("cannot write", errno);
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  // The data must be on disk before the rename publishes it, or a crash could leave the new
  // name pointing at an empty file (ext4 delayed allocation).
  if (fsync_retry(fd) != 0) abandon("cannot fsync", errno);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail("cannot close", path, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail("cannot rename into", path, err);
  }
  fsync_directory(dir);
}

void rename_atomic(const fs::path& from, const fs::path& to) {
  fsync_file(from);
  if (::rename(from.c_str(), to.c_str()) != 0)
    fail("cannot rename " + from.string() + " to", to, errno);
  const fs::path to_dir = parent_or_dot(to), from_dir = parent_or_dot(from);
  fsync_directory(to_dir);
  // A move between directories changes both; fsync the source too so the old name is gone.
  std::error_code ec;
  if (!fs::equivalent(to_dir, from_dir, ec)) fsync_directory(from_dir);
}

}  // namespace auvtune::io
