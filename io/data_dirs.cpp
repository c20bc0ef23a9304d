#include "io/data_dirs.hpp"

#include <cstdlib>
#include <fstream>
#include <string>

#include "io/engine_types.hpp"

#ifndef AUVTUNE_SOURCE_MARKER
#error "AUVTUNE_SOURCE_MARKER must name the build folder's source file (io/CMakeLists.txt sets it)"
#endif

namespace auvtune::io {
namespace fs = std::filesystem;
namespace {

struct DirSpec {
  const char* what;      // for messages: "config", "dashboard", "assets"
  const char* variable;  // the environment override
  const char* flag;      // the command-line override, or "" when there is none
  const char* name;      // under <prefix>/share/auvtune, and under the source folder
};

const DirSpec& spec_of(DataDir which) {
  // In the order of DataDir.
  static constexpr DirSpec kSpecs[] = {
      {"config", "AUVTUNE_CONFIG_DIR", "--config-dir", "config"},
      {"dashboard", "AUVTUNE_WEB_DIR", "--web", "web"},
      {"assets", "AUVTUNE_ASSETS_DIR", "", "assets"},
  };
  return kSpecs[static_cast<int>(which)];
}

// Where the executable's files are: the install tree's share/auvtune, or the source folder of
// the build folder it was built in. Looked up once; the executable does not move while it runs.
struct Roots {
  fs::path exe;
  fs::path share;  // <prefix>/share/auvtune, whether or not it exists
  bool installed = false;
  fs::path source;  // the build tree's source folder, when not installed and one was found
};

// The source folder a build folder's marker names, in `bin_dir` or a folder above it.
fs::path source_of_build_tree(const fs::path& bin_dir) {
  std::error_code ec;
  for (fs::path d = bin_dir; !d.empty(); d = d.parent_path()) {
    std::ifstream marker(d / AUVTUNE_SOURCE_MARKER);
    std::string source;
    if (marker && std::getline(marker, source) && fs::is_directory(source, ec)) return source;
    if (d == d.root_path()) break;
  }
  return {};
}

Roots find_roots() {
  Roots r;
  std::error_code ec;
  r.exe = fs::read_symlink("/proc/self/exe", ec);  // symlinks resolved: /usr/local/bin -> /opt
  if (ec) return r;
  const fs::path bin = r.exe.parent_path();
  r.share = bin.parent_path() / "share" / "auvtune";
  r.installed = fs::is_directory(r.share, ec);
  if (!r.installed) r.source = source_of_build_tree(bin);
  return r;
}

const Roots& roots() {
  static const Roots r = find_roots();
  return r;
}

std::string overrides(const DirSpec& s) {
  return std::string("; valid: ") + (*s.flag ? std::string(s.flag) + " DIR or " : "") + s.variable;
}

}  // namespace

fs::path data_dir(DataDir which) {
  const DirSpec& s = spec_of(which);
  std::error_code ec;
  if (const char* v = std::getenv(s.variable); v != nullptr && *v != '\0') {
    if (!fs::is_directory(v, ec))
      throw ConfigError(s.variable, std::string("config error: ") + s.variable + " " + v +
                                        " is not a folder; valid: an existing folder, or unset");
    return v;
  }
  const Roots& r = roots();
  fs::path dir;
  if (r.installed) {
    dir = r.share / s.name;
  } else if (!r.source.empty()) {
    dir = r.source / s.name;
    // The placeholder page until scripts/setup_web.sh has built the dashboard.
    if (which == DataDir::kWeb) dir /= fs::is_directory(dir / "dist", ec) ? "dist" : "placeholder";
  } else {
    const std::string where = r.exe.empty()
                                  ? "/proc/self/exe is unreadable"
                                  : r.share.string() + " does not exist and " +
                                        r.exe.parent_path().string() + " is in no build folder";
    throw ConfigError(
        s.variable, std::string("config error: no ") + s.what + " folder: " + where + overrides(s));
  }
  if (!fs::is_directory(dir, ec))
    throw ConfigError(s.variable, std::string("config error: the ") + s.what + " folder " +
                                      dir.string() + " does not exist" + overrides(s));
  return dir;
}

}  // namespace auvtune::io
