// An OSMesa (Mesa llvmpipe, software) OpenGL 3.3 core context: rendering without a display or
// GPU, so DISPLAY may be unset. The only file that includes osmesa.h, whose legacy GL/gl.h
// does not mix with glcorearb.h.
#pragma once

#include <cstdint>
#include <vector>

#include "gl_api.hpp"

namespace auvtune::render {

class OsMesaContext {
 public:
  // Throws RenderError when Mesa cannot make a 3.3 core context or lacks a function.
  OsMesaContext();
  ~OsMesaContext();
  OsMesaContext(OsMesaContext&& other) noexcept;
  OsMesaContext& operator=(OsMesaContext&& other) noexcept;
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;

  // Binds the context to the calling thread. The window-system buffer is a token 1x1: all
  // drawing goes to framebuffer objects, which have the real size.
  void make_current();
  // Unbinds whatever OSMesa context the calling thread has, so this one may next be used from
  // another thread.
  static void release_current();

  const gl::Api& api() const { return api_; }

 private:
  void* ctx_ = nullptr;  // OSMesaContext, kept opaque so that osmesa.h stays in the .cpp
  std::vector<std::uint8_t> token_buffer_;
  gl::Api api_;
};

// Makes a context current for a scope and releases it at the end, also on exceptions.
class CurrentContext {
 public:
  explicit CurrentContext(OsMesaContext& ctx) { ctx.make_current(); }
  ~CurrentContext() { OsMesaContext::release_current(); }
  CurrentContext(const CurrentContext&) = delete;
  CurrentContext& operator=(const CurrentContext&) = delete;
};

}  // namespace auvtune::render
