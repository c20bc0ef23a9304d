#include "scene_geometry.hpp"

#include <cmath>
#include <numbers>

#include "render_error.hpp"

namespace auvtune::render {

namespace {

std::array<float, 3> to_f(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

// The face through `c` spanned by the half-edges u and v, front side towards `inward`.
void add_face(std::vector<SurfaceVertex>& out, const Eigen::Vector3d& c, Eigen::Vector3d u,
              Eigen::Vector3d v, const Eigen::Vector3d& inward) {
  if (u.cross(v).dot(inward) < 0.0) std::swap(u, v);
  const Eigen::Vector3d q[4] = {c - u - v, c + u - v, c + u + v, c - u + v};
  for (int k : {0, 1, 2, 0, 2, 3}) out.push_back({to_f(q[k]), to_f(inward)});
}

}  // namespace

TankSurfaces tank_surfaces(const engine::TankConfig& tank) {
  TankSurfaces s;
  const Eigen::Vector3d c = tank.center_m, h = tank.size_m / 2;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  s.floor_first = static_cast<int>(s.vertices.size());
  add_face(s.vertices, c + h.z() * Z, h.x() * X, h.y() * Y, -Z);  // D is down: the floor's
                                                                  // inside faces -D
  s.floor_count = static_cast<int>(s.vertices.size()) - s.floor_first;
  s.walls_first = static_cast<int>(s.vertices.size());
  add_face(s.vertices, c - h.x() * X, h.y() * Y, h.z() * Z, X);
  add_face(s.vertices, c + h.x() * X, h.y() * Y, h.z() * Z, -X);
  add_face(s.vertices, c - h.y() * Y, h.x() * X, h.z() * Z, Y);
  add_face(s.vertices, c + h.y() * Y, h.x() * X, h.z() * Z, -Y);
  s.walls_count = static_cast<int>(s.vertices.size()) - s.walls_first;
  s.water_first = static_cast<int>(s.vertices.size());
  add_face(s.vertices, c - h.z() * Z, h.x() * X, h.y() * Y, Z);
  s.water_count = static_cast<int>(s.vertices.size()) - s.water_first;
  return s;
}

std::vector<MeshVertex> body_axes_arrows(double length_m) {
  constexpr int kSegments = 16;
  const double shaft_r = 0.022 * length_m, head_r = 0.06 * length_m, head_len = 0.18 * length_m;
  std::vector<MeshVertex> out;
  const Rgb colours[3] = {{0.90f, 0.12f, 0.10f}, {0.10f, 0.78f, 0.18f}, {0.12f, 0.30f, 0.95f}};
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d a = Eigen::Vector3d::Unit(axis);
    const Eigen::Vector3d u = Eigen::Vector3d::Unit((axis + 1) % 3);
    const Eigen::Vector3d v = Eigen::Vector3d::Unit((axis + 2) % 3);  // a x u = v
    auto put = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
      out.push_back({to_f(p), to_f(n.normalized()), colours[axis]});
    };
    const double shaft_end = length_m - head_len;
    // Cone slope: the side normal leans towards the tip by atan(head_r / head_len).
    const double lean = head_r / head_len;
    for (int i = 0; i < kSegments; ++i) {
      const double t0 = 2 * std::numbers::pi * i / kSegments;
      const double t1 = 2 * std::numbers::pi * (i + 1) / kSegments;
      const Eigen::Vector3d r0 = std::cos(t0) * u + std::sin(t0) * v;
      const Eigen::Vector3d r1 = std::cos(t1) * u + std::sin(t1) * v;
      // Shaft side.
      const Eigen::Vector3d b0 = shaft_r * r0, b1 = shaft_r * r1;
      const Eigen::Vector3d e0 = b0 + shaft_end * a, e1 = b1 + shaft_end * a;
      put(b0, r0), put(b1, r1), put(e1, r1);
      put(b0, r0), put(e1, r1), put(e0, r0);
      // Head base (facing -a) and side.
      const Eigen::Vector3d c = shaft_end * a, tip = length_m * a;
      const Eigen::Vector3d h0 = c + head_r * r0, h1 = c + head_r * r1;
      put(c, -a), put(h1, -a), put(h0, -a);
      put(h0, r0 + lean * a), put(h1, r1 + lean * a), put(tip, (r0 + r1) / 2 + lean * a);
    }
  }
  return out;
}

void fit_mesh_to_box(TriangleMesh& mesh, const Eigen::Vector3d& size_m) {
  Eigen::Vector3d reach = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) reach[k] = std::max(reach[k], std::abs(double(v.p_B_m[k])));
  for (int k = 0; k < 3; ++k)
    if (!(reach[k] > 1e-6))
      throw RenderError("the vehicle mesh is flat along body axis " + std::to_string(k));
  const Eigen::Vector3d s = (size_m / 2).cwiseQuotient(reach);
  for (auto& v : mesh.vertices) {
    Eigen::Vector3d n(v.n_B[0], v.n_B[1], v.n_B[2]);
    for (int k = 0; k < 3; ++k) v.p_B_m[k] = static_cast<float>(v.p_B_m[k] * s[k]);
    // Normals transform with the inverse transpose of the (diagonal) scale.
    v.n_B = to_f(n.cwiseQuotient(s).normalized());
  }
}

}  // namespace auvtune::render
