// GLSL 3.30 core sources of the scene renderer's five programs. Positions are in N (NED,
// metres) after the model matrix; lighting is Lambert from a fixed sun plus a weak headlight
// and ambient, then fog towards the water colour with distance from the eye.
#pragma once

namespace auvtune::render::shaders {

// Shared by the lit and surface programs: exponential fog, the look of turbid water.
#define AUVTUNE_GLSL_FOG                                            \
  "uniform vec3 u_eye_N;\n"                                         \
  "uniform vec3 u_fog_rgb;\n"                                       \
  "uniform float u_fog_per_m;\n"                                    \
  "vec3 fogged(vec3 c, vec3 p_N) {\n"                               \
  "  float f = 1.0 - exp(-u_fog_per_m * distance(u_eye_N, p_N));\n" \
  "  return mix(c, u_fog_rgb, f);\n"                                \
  "}\n"

// Meshes: vehicle, ghost, axes arrows. Vertex colours come from the OBJ materials.
inline constexpr const char* kLitVertex = R"(#version 330 core
layout(location = 0) in vec3 a_p_B;
layout(location = 1) in vec3 a_n_B;
layout(location = 2) in vec3 a_rgb;
uniform mat4 u_N_from_B;   // rotation and translation only, so mat3() of it turns normals
uniform mat4 u_clip_from_N;
out vec3 v_p_N;
out vec3 v_n_N;
out vec3 v_rgb;
void main() {
  vec4 p_N = u_N_from_B * vec4(a_p_B, 1.0);
  v_p_N = p_N.xyz;
  v_n_N = mat3(u_N_from_B) * a_n_B;
  v_rgb = a_rgb;
  gl_Position = u_clip_from_N * p_N;
}
)";

inline constexpr const char* kLitFragment = "#version 330 core\n" AUVTUNE_GLSL_FOG R"(
in vec3 v_p_N;
in vec3 v_n_N;
in vec3 v_rgb;
uniform vec3 u_sun_N;      // unit vector towards the light
uniform vec4 u_tint;       // rgb; a = share of the tint in place of the vertex colour
uniform float u_alpha;
uniform float u_rim;       // > 0: the ghost's outline, more opaque where the surface turns away
out vec4 o_rgba;
void main() {
  vec3 n = normalize(v_n_N);
  // Two-sided: the inner walls of the ducts are seen through their openings.
  if (!gl_FrontFacing) n = -n;
  vec3 to_eye = normalize(u_eye_N - v_p_N);
  float sun = max(dot(n, u_sun_N), 0.0);
  float facing = max(dot(n, to_eye), 0.0);
  vec3 base = mix(v_rgb, u_tint.rgb, u_tint.a);
  vec3 c = base * min(0.32 + 0.58 * sun + 0.22 * facing, 1.15);
  float rim = 1.0 - facing;
  float alpha = clamp(u_alpha + u_rim * rim * rim, 0.0, 1.0);
  o_rgba = vec4(fogged(min(c, vec3(1.0)), v_p_N), alpha);
}
)";

// Tank floor, walls and water surface, with a grid drawn from the world coordinates.
inline constexpr const char* kSurfaceVertex = R"(#version 330 core
layout(location = 0) in vec3 a_p_N;
layout(location = 1) in vec3 a_n_N;
uniform mat4 u_clip_from_N;
out vec3 v_p_N;
flat out vec3 v_n_N;
void main() {
  v_p_N = a_p_N;
  v_n_N = a_n_N;
  gl_Position = u_clip_from_N * vec4(a_p_N, 1.0);
}
)";

inline constexpr const char* kSurfaceFragment = "#version 330 core\n" AUVTUNE_GLSL_FOG R"(
in vec3 v_p_N;
flat in vec3 v_n_N;
uniform vec3 u_sun_N;
uniform vec3 u_base_rgb;
uniform vec3 u_major_rgb;
uniform vec3 u_minor_rgb;
uniform float u_alpha;
uniform float u_major_m;      // 0: no grid
uniform float u_minor_per_major;  // 0: no minor lines
uniform float u_line_px;      // width of a major line; minor lines are thinner
uniform vec4 u_shadow_N;      // xy: N, E of the vehicle; z: radius (m); w: strength (0 = none)
out vec4 o_rgba;

// Coverage of the grid lines of one spacing: 1 on a line, 0 away from it, antialiased over a
// pixel. q is in cells, q_px the cells per pixel (fwidth).
float grid(vec2 q, vec2 q_px, float width_px) {
  vec2 d_px = abs(fract(q - 0.5) - 0.5) / max(q_px, vec2(1e-6));
  return clamp(0.5 * width_px + 0.5 - min(d_px.x, d_px.y), 0.0, 1.0);
}

void main() {
  vec3 c = u_base_rgb;
  if (u_major_m > 0.0) {
    // The two coordinates in the plane of this face (its normal is along an axis).
    vec2 p = abs(v_n_N.z) > 0.5 ? v_p_N.xy : (abs(v_n_N.x) > 0.5 ? v_p_N.yz : v_p_N.xz);
    vec2 p_px = fwidth(p);
    vec2 major = p / u_major_m, major_px = p_px / u_major_m;
    if (u_minor_per_major > 0.0) {
      vec2 minor = major * u_minor_per_major, minor_px = major_px * u_minor_per_major;
      // Minor lines fade out where they would be closer than ~4 px and alias.
      float fade = 1.0 - clamp(4.0 * max(minor_px.x, minor_px.y) - 0.5, 0.0, 1.0);
      c = mix(c, u_minor_rgb, grid(minor, minor_px, 0.7 * u_line_px) * fade);
    }
    c = mix(c, u_major_rgb, grid(major, major_px, u_line_px));
  }
  if (u_shadow_N.w > 0.0) {
    float r = length(v_p_N.xy - u_shadow_N.xy) / u_shadow_N.z;
    c *= 1.0 - u_shadow_N.w * exp(-r * r);
  }
  float light = 0.75 + 0.25 * max(dot(v_n_N, u_sun_N), 0.0);
  o_rgba = vec4(fogged(c * light, v_p_N), u_alpha);
}
)";

// Depth only: the ghost's first pass. An empty fragment stage is the cheapest on llvmpipe.
inline constexpr const char* kDepthVertex = R"(#version 330 core
layout(location = 0) in vec3 a_p_B;
uniform mat4 u_N_from_B;
uniform mat4 u_clip_from_N;
void main() { gl_Position = u_clip_from_N * (u_N_from_B * vec4(a_p_B, 1.0)); }
)";

inline constexpr const char* kDepthFragment = R"(#version 330 core
void main() {}
)";

// The trail: each segment becomes a screen-space quad of u_width_px, clipped at the near plane
// first so that segments passing behind the eye do not explode.
inline constexpr const char* kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 a_p_N;
layout(location = 1) in vec4 a_rgba;
uniform mat4 u_clip_from_N;
out vec4 g_rgba;
void main() {
  g_rgba = a_rgba;
  gl_Position = u_clip_from_N * vec4(a_p_N, 1.0);
}
)";

inline constexpr const char* kLineGeometry = R"(#version 330 core
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
in vec4 g_rgba[];
out vec4 f_rgba;
uniform vec2 u_viewport_px;
uniform float u_width_px;
void emit(vec2 s_px, vec4 clip, vec4 rgba) {
  gl_Position = vec4(s_px / (0.5 * u_viewport_px) * clip.w, clip.z, clip.w);
  f_rgba = rgba;
  EmitVertex();
}
void main() {
  vec4 p0 = gl_in[0].gl_Position, p1 = gl_in[1].gl_Position;
  vec4 c0 = g_rgba[0], c1 = g_rgba[1];
  // Inside the near plane means z > -w in GL clip space.
  float d0 = p0.z + p0.w, d1 = p1.z + p1.w;
  if (d0 <= 0.0 && d1 <= 0.0) return;
  if (d0 < 0.0) { float t = d0 / (d0 - d1); p0 = mix(p0, p1, t); c0 = mix(c0, c1, t); }
  if (d1 < 0.0) { float t = d1 / (d1 - d0); p1 = mix(p1, p0, t); c1 = mix(c1, c0, t); }
  vec2 s0 = p0.xy / p0.w * 0.5 * u_viewport_px, s1 = p1.xy / p1.w * 0.5 * u_viewport_px;
  vec2 dir = s1 - s0;
  float len = length(dir);
  dir = len > 1e-4 ? dir / len : vec2(1.0, 0.0);
  // Half a width past each end: consecutive segments overlap at the joints, no notches.
  vec2 along = dir * 0.5 * u_width_px, across = vec2(-dir.y, dir.x) * 0.5 * u_width_px;
  emit(s0 - along - across, p0, c0);
  emit(s0 - along + across, p0, c0);
  emit(s1 + along - across, p1, c1);
  emit(s1 + along + across, p1, c1);
  EndPrimitive();
}
)";

inline constexpr const char* kLineFragment = R"(#version 330 core
in vec4 f_rgba;
out vec4 o_rgba;
void main() { o_rgba = f_rgba; }
)";

// Contact markers: round point sprites, a white core in a red ring, drawn over everything.
inline constexpr const char* kMarkerVertex = R"(#version 330 core
layout(location = 0) in vec3 a_p_N;
uniform mat4 u_clip_from_N;
uniform float u_size_px;
void main() {
  gl_Position = u_clip_from_N * vec4(a_p_N, 1.0);
  gl_PointSize = u_size_px;
}
)";

inline constexpr const char* kMarkerFragment = R"(#version 330 core
uniform float u_size_px;
out vec4 o_rgba;
void main() {
  float r = length(gl_PointCoord * 2.0 - 1.0);   // 0 at the centre, 1 at the rim
  float px = 2.0 / u_size_px;                    // one pixel in these units
  float inside = clamp((1.0 - r) / px, 0.0, 1.0);
  if (inside <= 0.0) discard;
  float core = clamp((0.4 - r) / px + 0.5, 0.0, 1.0);
  vec3 c = mix(vec3(0.85, 0.02, 0.10), vec3(1.0), core);
  o_rgba = vec4(c, inside);
}
)";

// A full-screen triangle from gl_VertexID, drawn first: the vertical gradient seen outside
// the tank (through the water surface, or from an eye outside it).
inline constexpr const char* kBackgroundVertex = R"(#version 330 core
out float v_up;
void main() {
  vec2 p = vec2(gl_VertexID == 1 ? 3.0 : -1.0, gl_VertexID == 2 ? 3.0 : -1.0);
  v_up = 0.5 * (p.y + 1.0);
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

inline constexpr const char* kBackgroundFragment = R"(#version 330 core
in float v_up;
uniform vec3 u_bottom_rgb;
uniform vec3 u_top_rgb;
out vec4 o_rgba;
void main() { o_rgba = vec4(mix(u_bottom_rgb, u_top_rgb, clamp(v_up, 0.0, 1.0)), 1.0); }
)";

#undef AUVTUNE_GLSL_FOG

}  // namespace auvtune::render::shaders
