#include "gl_api.hpp"

#include <string>

#include "render_error.hpp"

namespace auvtune::render::gl {

Api load_api(ProcLookup lookup) {
  Api api;
#define AUVTUNE_GL_LOAD(type, name)                      \
  api.name = reinterpret_cast<type>(lookup("gl" #name)); \
  if (!api.name) throw RenderError(std::string("OpenGL function gl" #name " is not available"));
  AUVTUNE_GL_FUNCTIONS(AUVTUNE_GL_LOAD)
#undef AUVTUNE_GL_LOAD
  return api;
}

}  // namespace auvtune::render::gl
