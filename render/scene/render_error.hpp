// The one exception type of the scene renderer: bad sizes, a mesh that does not load, an
// OpenGL context or shader that cannot be made. what() is one line that names the culprit.
#pragma once

#include <stdexcept>

namespace auvtune::render {

class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace auvtune::render
