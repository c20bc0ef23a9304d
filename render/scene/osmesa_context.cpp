#include "osmesa_context.hpp"

#include <GL/osmesa.h>

#include <utility>

#include "render_error.hpp"

namespace auvtune::render {

namespace {
OSMesaContext as_osmesa(void* p) { return static_cast<OSMesaContext>(p); }
}  // namespace

OsMesaContext::OsMesaContext() : token_buffer_(4, 0) {
  // Colour and depth live in the renderer's framebuffer objects, so the default framebuffer
  // needs neither depth nor stencil.
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx_)
    throw RenderError(
        "OSMesaCreateContextAttribs could not create an OpenGL 3.3 core context (needs Mesa's "
        "libOSMesa with llvmpipe)");
  try {
    make_current();
    api_ = gl::load_api(&OSMesaGetProcAddress);
  } catch (...) {
    release_current();
    OSMesaDestroyContext(as_osmesa(ctx_));
    throw;
  }
  release_current();
}

OsMesaContext::~OsMesaContext() {
  if (ctx_) OSMesaDestroyContext(as_osmesa(ctx_));
}

OsMesaContext::OsMesaContext(OsMesaContext&& other) noexcept
    : ctx_(std::exchange(other.ctx_, nullptr)),
      token_buffer_(std::move(other.token_buffer_)),
      api_(other.api_) {}

OsMesaContext& OsMesaContext::operator=(OsMesaContext&& other) noexcept {
  if (this != &other) {
    if (ctx_) OSMesaDestroyContext(as_osmesa(ctx_));
    ctx_ = std::exchange(other.ctx_, nullptr);
    token_buffer_ = std::move(other.token_buffer_);
    api_ = other.api_;
  }
  return *this;
}

void OsMesaContext::make_current() {
  if (!ctx_) throw RenderError("the OSMesa context was moved from");
  if (!OSMesaMakeCurrent(as_osmesa(ctx_), token_buffer_.data(), GL_UNSIGNED_BYTE, 1, 1))
    throw RenderError("OSMesaMakeCurrent failed");
}

void OsMesaContext::release_current() { OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0); }

}  // namespace auvtune::render
