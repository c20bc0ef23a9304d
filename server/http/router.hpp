// The route table: method and pattern ("/api/gains/{controller}") to a handler; a path that
// matches with another method gives the Allow list for a 405.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "http/session_base.hpp"

namespace auvtune::server {

using PathParams = std::map<std::string, std::string>;
using Handler = std::function<void(std::shared_ptr<HttpSessionBase>, const Request&, PathParams&)>;

class Router {
 public:
  struct Route {
    http::verb method;
    std::string pattern;
    std::vector<std::string> parts;
    Handler handler;
  };
  struct Match {
    const Handler* handler = nullptr;  // null: no route for this method
    PathParams params;
    std::string allow;  // the methods the path has, when it has the route but not this method
  };

  void add(http::verb method, std::string pattern, Handler handler);
  Match match(http::verb method, const std::string& path) const;
  const std::vector<Route>& routes() const { return routes_; }

 private:
  std::vector<Route> routes_;
};

}  // namespace auvtune::server
