// Geometry the renderer builds on the CPU: the tank's inner surfaces, the body-axes arrows and
// the fit of the vehicle mesh to its collision box. No GL here, so tests can check it.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "config.hpp"
#include "obj_mesh.hpp"

namespace auvtune::render {

struct SurfaceVertex {
  std::array<float, 3> p_N_m;
  std::array<float, 3> n_N;  // unit, pointing into the tank
};

// Two triangles per face, counter-clockwise seen from inside the tank, so that culling back
// faces hides whichever wall stands between an outside eye and the vehicle.
struct TankSurfaces {
  std::vector<SurfaceVertex> vertices;
  int floor_first = 0, floor_count = 0;
  int walls_first = 0, walls_count = 0;
  int water_first = 0, water_count = 0;  // the top face: the water surface at D = min
};
TankSurfaces tank_surfaces(const engine::TankConfig& tank);

// Three arrows from the body origin along +x (red), +y (green), +z (blue), length_m long.
std::vector<MeshVertex> body_axes_arrows(double length_m);

// Scales the mesh per axis about the body origin so that its largest |coordinate| along each
// body axis is half of size_m (the collision box, centred at the origin); normals follow the
// inverse scale. Throws RenderError if the mesh is flat along an axis.
void fit_mesh_to_box(TriangleMesh& mesh, const Eigen::Vector3d& size_m);

}  // namespace auvtune::render
