#include "scene_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "io/data_dirs.hpp"
#include "osmesa_context.hpp"
#include "scene_geometry.hpp"
#include "scene_shaders.hpp"

namespace auvtune::render {

std::filesystem::path default_mesh_path() {
  return io::data_dir(io::DataDir::kAssets) / "auv.obj";
}

namespace {

// The look of the picture, in one place.
namespace style {
constexpr float kFogRgb[3] = {0.18f, 0.40f, 0.52f};
constexpr float kFogPerM = 0.035f;  // ~30 % at 10 m
constexpr float kBackgroundTop[3] = {0.62f, 0.80f, 0.92f};
constexpr float kBackgroundBottom[3] = {0.10f, 0.26f, 0.38f};
constexpr float kFloorRgb[3] = {0.80f, 0.85f, 0.86f};
constexpr float kWallRgb[3] = {0.86f, 0.91f, 0.93f};
constexpr float kMajorLineRgb[3] = {0.30f, 0.40f, 0.47f};
constexpr float kMinorLineRgb[3] = {0.60f, 0.68f, 0.72f};
constexpr float kWaterRgb[3] = {0.45f, 0.72f, 0.88f};
constexpr float kWaterAlpha = 0.45f;
constexpr float kGridMajorM = 1.0f;
constexpr float kGridMinorPerMajor = 4.0f;  // 0.25 m minor lines, floor only
constexpr float kGhostRgb[3] = {0.70f, 0.95f, 1.00f};
constexpr float kGhostAlpha = 0.28f;
constexpr float kGhostRim = 0.65f;
constexpr float kTrailRgb[3] = {1.00f, 0.22f, 0.70f};
constexpr float kTrailOldRgb[3] = {0.96f, 0.80f, 0.90f};  // the oldest end, paler
constexpr double kAxesLengthPerBox = 1.1;                 // arrow length / longest box side
}  // namespace style

// Sun from above, a little from ahead and starboard: top faces bright, sides readable.
const Eigen::Vector3f kSunN = Eigen::Vector3f(0.35f, 0.25f, -1.0f).normalized();

Eigen::Matrix4f to_f(const Eigen::Matrix4d& m) { return m.cast<float>(); }

Eigen::Matrix4d N_from_B(const Eigen::Quaterniond& q_NB, const Eigen::Vector3d& p_N_m) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = q_NB.normalized().toRotationMatrix();
  T.block<3, 1>(0, 3) = p_N_m;
  return T;
}

}  // namespace

// GL objects are not deleted one by one: they go with the context.
struct SceneRenderer::Impl {
  OsMesaContext ctx;  // first member: made first, destroyed last
  const gl::Api& g;
  int width = 0, height = 0;
  int samples = 0;
  engine::TankConfig tank;
  Eigen::Vector3d vehicle_size_m;

  GLuint fbo_draw = 0, fbo_resolve = 0;
  GLuint rb_color_draw = 0, rb_depth_draw = 0, rb_color_resolve = 0;
  GLuint prog_lit = 0, prog_depth = 0, prog_surface = 0, prog_line = 0, prog_marker = 0,
         prog_background = 0;
  GLuint vao_vehicle = 0, vao_axes = 0, vao_tank = 0, vao_trail = 0, vao_contacts = 0,
         vao_empty = 0;
  GLuint vbo_vehicle = 0, vbo_axes = 0, vbo_tank = 0, vbo_trail = 0, vbo_contacts = 0;
  int vehicle_vertices = 0, axes_vertices = 0;
  TankSurfaces tank_ranges;
  std::vector<std::uint8_t> readback;

  // What every pass of one picture needs.
  struct View {
    Eigen::Matrix4f clip_from_N;
    Eigen::Vector3f eye_N;
    float px_scale;  // line widths and marker sizes per picture size
  };

  Impl(const SceneSetup& setup, int w, int h);
  void build_programs();
  void build_framebuffers(int requested_samples);
  void upload_static(TriangleMesh mesh);
  void check(const char* where) const;

  Image draw(const SceneFrame& frame, CameraPreset preset);
  void draw_background();
  void draw_tank(const View& view, const Eigen::Vector3d& p_N_m);
  void draw_mesh(const View& view, GLuint vao, int vertices, const Eigen::Matrix4d& N_from_B);
  void draw_trail(const View& view, const std::vector<Eigen::Vector3d>& trail_N_m);
  void draw_water(const View& view);
  void draw_ghost(const View& view, const Eigen::Matrix4d& N_from_B);
  void draw_contacts(const View& view, const std::vector<Eigen::Vector3d>& contacts_N_m);
  Image read_image();
  void use_surface_program(const View& view);
  void use_lit_program(const View& view, const Eigen::Matrix4d& N_from_B);

  GLint loc(GLuint prog, const char* name) const { return g.GetUniformLocation(prog, name); }
  void set_mat4(GLuint prog, const char* name, const Eigen::Matrix4f& m) const {
    g.UniformMatrix4fv(loc(prog, name), 1, GL_FALSE, m.data());  // Eigen is column-major, as GL
  }
  void set3(GLuint prog, const char* name, const float* v) const {
    g.Uniform3f(loc(prog, name), v[0], v[1], v[2]);
  }
  void set3(GLuint prog, const char* name, const Eigen::Vector3f& v) const {
    g.Uniform3f(loc(prog, name), v.x(), v.y(), v.z());
  }
  // Per-picture vertices (trail, contacts) replace the buffer's contents.
  void upload_stream(GLuint vbo, const std::vector<float>& v) const {
    g.BindBuffer(GL_ARRAY_BUFFER, vbo);
    g.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STREAM_DRAW);
  }
  void set_fog(GLuint prog, const Eigen::Vector3f& eye_N) const {
    set3(prog, "u_eye_N", eye_N);
    set3(prog, "u_fog_rgb", style::kFogRgb);
    g.Uniform1f(loc(prog, "u_fog_per_m"), style::kFogPerM);
  }
};

namespace {

void check_size(int width_px, int height_px) {
  auto bad = [](int v) { return v < 1 || v > kMaxImageSidePx; };
  if (bad(width_px) || bad(height_px))
    throw RenderError("image size " + std::to_string(width_px) + "x" + std::to_string(height_px) +
                      " is out of range: " + (bad(width_px) ? "width " : "height ") +
                      std::to_string(bad(width_px) ? width_px : height_px) + " must be in 1.." +
                      std::to_string(kMaxImageSidePx) + " px");
}

GLuint compile(const gl::Api& g, GLenum type, const char* source, const char* what) {
  const GLuint s = g.CreateShader(type);
  g.ShaderSource(s, 1, &source, nullptr);
  g.CompileShader(s);
  GLint ok = 0;
  g.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    g.GetShaderInfoLog(s, sizeof log, nullptr, log);
    g.DeleteShader(s);
    throw RenderError(std::string("shader ") + what + " does not compile: " + log);
  }
  return s;
}

GLuint link(const gl::Api& g, const char* what, const char* vs, const char* fs,
            const char* gs = nullptr) {
  const GLuint p = g.CreateProgram();
  const GLuint shaders[3] = {compile(g, GL_VERTEX_SHADER, vs, what),
                             compile(g, GL_FRAGMENT_SHADER, fs, what),
                             gs ? compile(g, GL_GEOMETRY_SHADER, gs, what) : 0u};
  for (GLuint s : shaders)
    if (s) g.AttachShader(p, s);
  g.LinkProgram(p);
  for (GLuint s : shaders)
    if (s) g.DeleteShader(s);  // flagged; freed with the program
  GLint ok = 0;
  g.GetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    g.GetProgramInfoLog(p, sizeof log, nullptr, log);
    throw RenderError(std::string("shader program ") + what + " does not link: " + log);
  }
  return p;
}

// One interleaved float attribute layout: (location, component count, offset in floats).
struct Attribute {
  GLuint location;
  GLint components;
  int offset_floats;
};

GLuint make_vao(const gl::Api& g, GLuint vbo, int stride_floats,
                std::initializer_list<Attribute> attributes) {
  GLuint vao = 0;
  g.GenVertexArrays(1, &vao);
  g.BindVertexArray(vao);
  g.BindBuffer(GL_ARRAY_BUFFER, vbo);
  for (const Attribute& a : attributes) {
    g.EnableVertexAttribArray(a.location);
    g.VertexAttribPointer(a.location, a.components, GL_FLOAT, GL_FALSE,
                          stride_floats * static_cast<GLsizei>(sizeof(float)),
                          reinterpret_cast<const void*>(a.offset_floats * sizeof(float)));
  }
  g.BindVertexArray(0);
  return vao;
}

GLuint make_buffer(const gl::Api& g, const void* data, std::size_t bytes) {
  GLuint vbo = 0;
  g.GenBuffers(1, &vbo);
  g.BindBuffer(GL_ARRAY_BUFFER, vbo);
  g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(bytes), data, GL_STATIC_DRAW);
  return vbo;
}

static_assert(sizeof(MeshVertex) == 9 * sizeof(float), "MeshVertex is uploaded as 9 floats");
static_assert(sizeof(SurfaceVertex) == 6 * sizeof(float), "SurfaceVertex is 6 floats");

}  // namespace

SceneRenderer::Impl::Impl(const SceneSetup& setup, int w, int h)
    : g(ctx.api()), width(w), height(h), tank(setup.tank), vehicle_size_m(setup.vehicle.size_m) {
  TriangleMesh mesh = load_obj(setup.mesh_path);
  fit_mesh_to_box(mesh, vehicle_size_m);
  CurrentContext current(ctx);
  build_programs();
  build_framebuffers(setup.msaa_samples);
  upload_static(std::move(mesh));
  readback.resize(static_cast<std::size_t>(width) * height * 4);
  check("set-up");
}

void SceneRenderer::Impl::check(const char* where) const {
  if (const GLenum e = g.GetError(); e != GL_NO_ERROR) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%04x", e);
    throw RenderError(std::string("OpenGL error ") + hex + " in " + where);
  }
}

void SceneRenderer::Impl::build_programs() {
  prog_lit = link(g, "lit", shaders::kLitVertex, shaders::kLitFragment);
  prog_depth = link(g, "depth", shaders::kDepthVertex, shaders::kDepthFragment);
  prog_surface = link(g, "surface", shaders::kSurfaceVertex, shaders::kSurfaceFragment);
  prog_line = link(g, "line", shaders::kLineVertex, shaders::kLineFragment, shaders::kLineGeometry);
  prog_marker = link(g, "marker", shaders::kMarkerVertex, shaders::kMarkerFragment);
  prog_background = link(g, "background", shaders::kBackgroundVertex, shaders::kBackgroundFragment);
}

void SceneRenderer::Impl::build_framebuffers(int requested_samples) {
  GLint max_samples = 0;
  g.GetIntegerv(GL_MAX_SAMPLES, &max_samples);
  samples = requested_samples > 1 ? std::min(requested_samples, int(max_samples)) : 0;
  auto renderbuffer = [&](GLenum format, int n) {
    GLuint rb = 0;
    g.GenRenderbuffers(1, &rb);
    g.BindRenderbuffer(GL_RENDERBUFFER, rb);
    g.RenderbufferStorageMultisample(GL_RENDERBUFFER, n, format, width, height);
    return rb;
  };
  auto complete = [&](const char* what) {
    if (g.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw RenderError(std::string("the ") + what + " framebuffer is incomplete at " +
                        std::to_string(width) + "x" + std::to_string(height));
  };
  // The picture is read from a single-sample colour buffer; with MSAA the drawing happens in a
  // multisampled one and is resolved into it by a blit.
  rb_color_resolve = renderbuffer(GL_RGBA8, 0);
  g.GenFramebuffers(1, &fbo_resolve);
  g.BindFramebuffer(GL_FRAMEBUFFER, fbo_resolve);
  g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                            rb_color_resolve);
  if (samples > 0) {
    complete("resolve");
    rb_color_draw = renderbuffer(GL_RGBA8, samples);
    g.GenFramebuffers(1, &fbo_draw);
    g.BindFramebuffer(GL_FRAMEBUFFER, fbo_draw);
    g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_color_draw);
  } else {
    fbo_draw = fbo_resolve;
  }
  rb_depth_draw = renderbuffer(GL_DEPTH_COMPONENT24, samples);
  g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_depth_draw);
  complete("drawing");
}

void SceneRenderer::Impl::upload_static(TriangleMesh mesh) {
  vehicle_vertices = static_cast<int>(mesh.vertices.size());
  vbo_vehicle = make_buffer(g, mesh.vertices.data(), mesh.vertices.size() * sizeof(MeshVertex));
  vao_vehicle = make_vao(g, vbo_vehicle, 9, {{0, 3, 0}, {1, 3, 3}, {2, 3, 6}});

  const auto axes = body_axes_arrows(style::kAxesLengthPerBox * vehicle_size_m.maxCoeff());
  axes_vertices = static_cast<int>(axes.size());
  vbo_axes = make_buffer(g, axes.data(), axes.size() * sizeof(MeshVertex));
  vao_axes = make_vao(g, vbo_axes, 9, {{0, 3, 0}, {1, 3, 3}, {2, 3, 6}});

  tank_ranges = tank_surfaces(tank);
  vbo_tank = make_buffer(g, tank_ranges.vertices.data(),
                         tank_ranges.vertices.size() * sizeof(SurfaceVertex));
  vao_tank = make_vao(g, vbo_tank, 6, {{0, 3, 0}, {1, 3, 3}});

  vbo_trail = make_buffer(g, nullptr, 0);
  vao_trail = make_vao(g, vbo_trail, 7, {{0, 3, 0}, {1, 4, 3}});
  vbo_contacts = make_buffer(g, nullptr, 0);
  vao_contacts = make_vao(g, vbo_contacts, 3, {{0, 3, 0}});
  g.GenVertexArrays(1, &vao_empty);
}

Image SceneRenderer::Impl::draw(const SceneFrame& frame, CameraPreset preset) {
  CurrentContext current(ctx);
  const Camera cam = make_camera(preset, frame.q_NB, frame.p_N_m, vehicle_size_m);
  // Line widths and marker sizes grow with the picture, slower than its height: a thumbnail
  // needs lines of a pixel or two, a 1080p figure not lines of eight.
  const View view{to_f(clip_from_view(cam, double(width) / height) * view_from_N(cam)),
                  cam.eye_N_m.cast<float>(), std::max(1.0f, std::sqrt(height / 240.0f))};

  g.BindFramebuffer(GL_FRAMEBUFFER, fbo_draw);
  g.Viewport(0, 0, width, height);
  g.DepthMask(GL_TRUE);
  g.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  g.ClearDepth(1.0);
  g.Clear(GL_DEPTH_BUFFER_BIT);  // the background covers every pixel's colour
  // Blending never lowers the destination alpha, so the picture stays opaque.
  g.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);

  // Opaque first, then the translucent water and ghost, then the markers over everything.
  draw_background();
  draw_tank(view, frame.p_N_m);
  draw_mesh(view, vao_vehicle, vehicle_vertices, N_from_B(frame.q_NB, frame.p_N_m));
  draw_mesh(view, vao_axes, axes_vertices, N_from_B(frame.q_NB, frame.p_N_m));
  draw_trail(view, frame.trail_N_m);
  draw_water(view);
  if (frame.q_NB_desired) draw_ghost(view, N_from_B(*frame.q_NB_desired, frame.p_N_m));
  draw_contacts(view, frame.contacts_N_m);
  return read_image();
}

void SceneRenderer::Impl::draw_background() {
  // Drawn first, without a depth test, over every pixel: on llvmpipe that is cheaper than
  // drawing it last at the far plane. It shows where the eye sees out of the tank: through the
  // water surface, or from outside a wall.
  g.Disable(GL_DEPTH_TEST);
  g.Disable(GL_BLEND);
  g.UseProgram(prog_background);
  set3(prog_background, "u_top_rgb", style::kBackgroundTop);
  set3(prog_background, "u_bottom_rgb", style::kBackgroundBottom);
  g.BindVertexArray(vao_empty);
  g.DrawArrays(GL_TRIANGLES, 0, 3);
}

void SceneRenderer::Impl::use_surface_program(const View& view) {
  g.UseProgram(prog_surface);
  set_mat4(prog_surface, "u_clip_from_N", view.clip_from_N);
  set_fog(prog_surface, view.eye_N);
  set3(prog_surface, "u_sun_N", kSunN);
}

void SceneRenderer::Impl::draw_tank(const View& view, const Eigen::Vector3d& p_N_m) {
  // Back faces culled: the faces look into the tank, so a wall between an outside eye and the
  // vehicle disappears.
  g.Enable(GL_DEPTH_TEST);
  g.DepthFunc(GL_LESS);
  g.DepthMask(GL_TRUE);
  g.Disable(GL_BLEND);
  g.Enable(GL_CULL_FACE);
  g.CullFace(GL_BACK);
  use_surface_program(view);
  set3(prog_surface, "u_major_rgb", style::kMajorLineRgb);
  set3(prog_surface, "u_minor_rgb", style::kMinorLineRgb);
  g.Uniform1f(loc(prog_surface, "u_alpha"), 1.0f);
  g.Uniform1f(loc(prog_surface, "u_major_m"), style::kGridMajorM);
  g.Uniform1f(loc(prog_surface, "u_line_px"), 1.4f * view.px_scale);
  g.BindVertexArray(vao_tank);

  // A soft shadow straight below the vehicle tells its height above the floor.
  const double floor_z = tank.center_m.z() + tank.size_m.z() / 2;
  const double height_m = std::max(0.0, floor_z - p_N_m.z());
  const double radius_m = 0.45 * vehicle_size_m.head<2>().norm() + 0.08 * height_m;
  const double strength = 0.45 / (1.0 + 0.25 * height_m);
  g.Uniform4f(loc(prog_surface, "u_shadow_N"), float(p_N_m.x()), float(p_N_m.y()), float(radius_m),
              float(strength));
  g.Uniform1f(loc(prog_surface, "u_minor_per_major"), style::kGridMinorPerMajor);
  set3(prog_surface, "u_base_rgb", style::kFloorRgb);
  g.DrawArrays(GL_TRIANGLES, tank_ranges.floor_first, tank_ranges.floor_count);

  g.Uniform4f(loc(prog_surface, "u_shadow_N"), 0.0f, 0.0f, 1.0f, 0.0f);
  g.Uniform1f(loc(prog_surface, "u_minor_per_major"), 0.0f);  // walls: 1 m lines only
  set3(prog_surface, "u_base_rgb", style::kWallRgb);
  g.DrawArrays(GL_TRIANGLES, tank_ranges.walls_first, tank_ranges.walls_count);
  g.Disable(GL_CULL_FACE);
}

void SceneRenderer::Impl::use_lit_program(const View& view, const Eigen::Matrix4d& N_from_B) {
  g.UseProgram(prog_lit);
  set_mat4(prog_lit, "u_clip_from_N", view.clip_from_N);
  set_mat4(prog_lit, "u_N_from_B", to_f(N_from_B));
  set_fog(prog_lit, view.eye_N);
  set3(prog_lit, "u_sun_N", kSunN);
}

void SceneRenderer::Impl::draw_mesh(const View& view, GLuint vao, int vertices,
                                    const Eigen::Matrix4d& N_from_B) {
  g.Enable(GL_DEPTH_TEST);
  g.DepthMask(GL_TRUE);
  g.Disable(GL_BLEND);
  use_lit_program(view, N_from_B);
  g.Uniform4f(loc(prog_lit, "u_tint"), 0.0f, 0.0f, 0.0f, 0.0f);
  g.Uniform1f(loc(prog_lit, "u_alpha"), 1.0f);
  g.Uniform1f(loc(prog_lit, "u_rim"), 0.0f);
  g.BindVertexArray(vao);
  g.DrawArrays(GL_TRIANGLES, 0, vertices);
}

void SceneRenderer::Impl::draw_trail(const View& view, const std::vector<Eigen::Vector3d>& trail) {
  if (trail.size() < 2) return;
  // Opaque, older positions paler: translucent segments would darken where they overlap at the
  // joints.
  std::vector<float> v;
  v.reserve(trail.size() * 7);
  const double newest = double(trail.size() - 1);
  for (std::size_t i = 0; i < trail.size(); ++i) {
    const float age = 1.0f - float(i / newest);  // 0 newest .. 1 oldest
    v.insert(v.end(), {float(trail[i].x()), float(trail[i].y()), float(trail[i].z())});
    for (int k = 0; k < 3; ++k)
      v.push_back(style::kTrailRgb[k] + age * (style::kTrailOldRgb[k] - style::kTrailRgb[k]));
    v.push_back(1.0f);
  }
  upload_stream(vbo_trail, v);
  g.Enable(GL_DEPTH_TEST);
  g.DepthMask(GL_TRUE);
  g.Disable(GL_BLEND);
  g.UseProgram(prog_line);
  set_mat4(prog_line, "u_clip_from_N", view.clip_from_N);
  g.Uniform2f(loc(prog_line, "u_viewport_px"), float(width), float(height));
  g.Uniform1f(loc(prog_line, "u_width_px"), 2.5f * view.px_scale);
  g.BindVertexArray(vao_trail);
  g.DrawArrays(GL_LINE_STRIP, 0, GLsizei(trail.size()));
}

void SceneRenderer::Impl::draw_water(const View& view) {
  // Translucent and seen from both sides; it does not hide what lies beyond it.
  g.Enable(GL_DEPTH_TEST);
  g.DepthMask(GL_FALSE);
  g.Enable(GL_BLEND);
  use_surface_program(view);
  g.Uniform1f(loc(prog_surface, "u_major_m"), 0.0f);
  g.Uniform1f(loc(prog_surface, "u_alpha"), style::kWaterAlpha);
  g.Uniform4f(loc(prog_surface, "u_shadow_N"), 0.0f, 0.0f, 1.0f, 0.0f);
  set3(prog_surface, "u_base_rgb", style::kWaterRgb);
  g.BindVertexArray(vao_tank);
  g.DrawArrays(GL_TRIANGLES, tank_ranges.water_first, tank_ranges.water_count);
}

void SceneRenderer::Impl::draw_ghost(const View& view, const Eigen::Matrix4d& N_from_B) {
  // A depth-only pass first keeps only the ghost's nearest surface, so it blends once and reads
  // as one translucent shell. The polygon offset lets the vehicle win where the two coincide:
  // zero attitude error shows no ghost rather than z-fighting.
  g.Enable(GL_DEPTH_TEST);
  g.Enable(GL_POLYGON_OFFSET_FILL);
  g.PolygonOffset(1.0f, 4.0f);
  g.BindVertexArray(vao_vehicle);
  g.UseProgram(prog_depth);
  set_mat4(prog_depth, "u_clip_from_N", view.clip_from_N);
  set_mat4(prog_depth, "u_N_from_B", to_f(N_from_B));
  g.ColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  g.DepthMask(GL_TRUE);
  g.DepthFunc(GL_LESS);
  g.DrawArrays(GL_TRIANGLES, 0, vehicle_vertices);

  g.ColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  g.DepthMask(GL_FALSE);
  g.DepthFunc(GL_LEQUAL);
  g.Enable(GL_BLEND);
  use_lit_program(view, N_from_B);
  g.Uniform4f(loc(prog_lit, "u_tint"), style::kGhostRgb[0], style::kGhostRgb[1],
              style::kGhostRgb[2], 1.0f);
  g.Uniform1f(loc(prog_lit, "u_alpha"), style::kGhostAlpha);
  g.Uniform1f(loc(prog_lit, "u_rim"), style::kGhostRim);
  g.DrawArrays(GL_TRIANGLES, 0, vehicle_vertices);
  g.DepthFunc(GL_LESS);
  g.Disable(GL_POLYGON_OFFSET_FILL);
}

void SceneRenderer::Impl::draw_contacts(const View& view,
                                        const std::vector<Eigen::Vector3d>& contacts) {
  if (contacts.empty()) return;
  // Over everything: a contact point is usually on the far side of the hull.
  std::vector<float> v;
  for (const auto& p : contacts) v.insert(v.end(), {float(p.x()), float(p.y()), float(p.z())});
  upload_stream(vbo_contacts, v);
  g.Disable(GL_DEPTH_TEST);
  g.Enable(GL_BLEND);
  g.Enable(GL_PROGRAM_POINT_SIZE);
  g.UseProgram(prog_marker);
  set_mat4(prog_marker, "u_clip_from_N", view.clip_from_N);
  g.Uniform1f(loc(prog_marker, "u_size_px"), 14.0f * view.px_scale);
  g.BindVertexArray(vao_contacts);
  g.DrawArrays(GL_POINTS, 0, GLsizei(contacts.size()));
  g.Disable(GL_PROGRAM_POINT_SIZE);
}

Image SceneRenderer::Impl::read_image() {
  if (samples > 0) {
    g.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_draw);
    g.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_resolve);
    g.BlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  g.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_resolve);
  g.PixelStorei(GL_PACK_ALIGNMENT, 1);
  g.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, readback.data());
  check("render");
  // GL rows go bottom-up; Image rows top-down.
  Image img;
  img.width = width;
  img.height = height;
  img.rgba.resize(readback.size());
  const std::size_t row = static_cast<std::size_t>(width) * 4;
  for (int y = 0; y < height; ++y)
    std::memcpy(img.rgba.data() + y * row, readback.data() + (height - 1 - y) * row, row);
  return img;
}

SceneRenderer::SceneRenderer(const SceneSetup& setup, int width_px, int height_px)
    : impl_((check_size(width_px, height_px), std::make_unique<Impl>(setup, width_px, height_px))) {
}
SceneRenderer::~SceneRenderer() = default;
SceneRenderer::SceneRenderer(SceneRenderer&&) noexcept = default;
SceneRenderer& SceneRenderer::operator=(SceneRenderer&&) noexcept = default;

int SceneRenderer::width_px() const { return impl_->width; }
int SceneRenderer::height_px() const { return impl_->height; }

Image SceneRenderer::render(const SceneFrame& frame, CameraPreset camera) {
  if (!impl_) throw RenderError("render() on a moved-from SceneRenderer");
  return impl_->draw(frame, camera);
}

std::optional<Eigen::Vector2d> SceneRenderer::project(const SceneFrame& frame, CameraPreset camera,
                                                      const Eigen::Vector3d& p_N_m) const {
  if (!impl_) throw RenderError("project() on a moved-from SceneRenderer");
  const Camera cam = make_camera(camera, frame.q_NB, frame.p_N_m, impl_->vehicle_size_m);
  const Eigen::Matrix4d clip_from_N =
      clip_from_view(cam, double(impl_->width) / impl_->height) * view_from_N(cam);
  return project_to_pixels(clip_from_N, impl_->width, impl_->height, p_N_m, cam.near_m);
}

}  // namespace auvtune::render
