// The OpenAPI document stays true: every route the server registers is in it, and it lists
// nothing the server does not serve.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "http_server.hpp"
#include "io/config_json.hpp"
#include "openapi.hpp"

namespace auvtune::server {
namespace {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

TEST(OpenApi, DocumentsExactlyTheRegisteredRoutes) {
  const auto data = std::filesystem::temp_directory_path() / "auvtune-routes-test";
  std::filesystem::remove_all(data);
  ServerOptions o;
  o.port = 0;
  o.data_dir = data;
  o.config_dir = std::string(AUVTUNE_SOURCE_DIR) + "/config";
  o.workers = 1;
  Server server(o);

  const auto doc = io::Json::parse(openapi_document());
  ASSERT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
  std::set<std::pair<std::string, std::string>> documented, registered;
  for (auto p = doc["paths"].begin(); p != doc["paths"].end(); ++p)
    for (auto m = p.value().begin(); m != p.value().end(); ++m)
      if (m.key() != "parameters") documented.insert({m.key(), p.key()});
  for (const auto& r : server.routes()) registered.insert({lower(r.method), r.pattern});

  ASSERT_GE(registered.size(), 18u);
  for (const auto& r : registered)
    EXPECT_TRUE(documented.count(r)) << r.first << " " << r.second << " is served but not documented";
  for (const auto& d : documented)
    EXPECT_TRUE(registered.count(d)) << d.first << " " << d.second << " is documented but not served";
  std::filesystem::remove_all(data);
}

}  // namespace
}  // namespace auvtune::server
