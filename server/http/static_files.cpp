#include "http/static_files.hpp"

#include <fstream>
#include <sstream>

#include "http/responses.hpp"

namespace auvtune::server {

std::map<std::string, StaticFile> load_static(const std::filesystem::path& root) {
  std::map<std::string, StaticFile> files;
  std::error_code ec;
  if (root.empty() || !std::filesystem::is_directory(root, ec)) return files;
  for (auto it = std::filesystem::recursive_directory_iterator(root, ec);
       it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    if (ec || !it->is_regular_file()) continue;
    std::ifstream in(it->path(), std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    // Appended, not "/" + ...: GCC 12 warns falsely (-Wrestrict) on that concatenation here.
    std::string url = "/";
    url += std::filesystem::relative(it->path(), root).generic_string();
    files[url] = {ss.str(), content_type_for(it->path())};
  }
  return files;
}

}  // namespace auvtune::server

