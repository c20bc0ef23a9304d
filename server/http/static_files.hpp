// The dashboard's files: an allowlist of every regular file under the web build output, read
// once at start-up. No request ever reaches the filesystem through a path it spelled.
#pragma once

#include <filesystem>
#include <map>
#include <string>

namespace auvtune::server {

struct StaticFile {
  std::string body, type;
};

// URL path ("/index.html", "/assets/x.js") -> file; empty if `root` is not a folder.
std::map<std::string, StaticFile> load_static(const std::filesystem::path& root);

}  // namespace auvtune::server
