// Off-screen pictures of the vehicle in its tank (issue 5), drawn with OpenGL 3.3 core on
// Mesa's OSMesa/llvmpipe: no display, no GPU, DISPLAY may be unset. What is drawn: the tank's
// floor and walls with a 1 m grid (and 0.25 m lines on the floor) for scale, the translucent
// water surface, the vehicle mesh (assets/auv.obj), the desired attitude as a translucent ghost
// at the same position, the trail of past positions, body axes (x red, y green, z blue) and
// contact markers. Lighting is Lambert + ambient with a little underwater fog.
//
// Threads: a SceneRenderer owns one OSMesa context. Use it from one thread at a time; it makes
// its context current at the start of every call and releases it at the end, so several
// renderers may share a thread and renderers in different threads run concurrently.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "camera.hpp"
#include "config.hpp"
#include "image.hpp"
#include "render_error.hpp"

namespace auvtune::render {


// What changes from one picture to the next.
struct SceneFrame {
  Eigen::Quaterniond q_NB = Eigen::Quaterniond::Identity();  // vehicle attitude, body to NED
  Eigen::Vector3d p_N_m = Eigen::Vector3d::Zero();           // vehicle position (box centre)
  std::optional<Eigen::Quaterniond> q_NB_desired;            // ghost; none = not drawn
  std::vector<Eigen::Vector3d> trail_N_m;                    // past positions, oldest first
  std::vector<Eigen::Vector3d> contacts_N_m;                 // contact points to mark
  double t_s = 0.0;                                          // time of the frame (no caption)
};

// auv.obj in the assets folder: AUVTUNE_ASSETS_DIR, else the install's or the build tree's
// (io/data_dirs.hpp); throws ConfigError when there is none.
std::filesystem::path default_mesh_path();

// What stays fixed for a renderer's life.
struct SceneSetup {
  engine::TankConfig tank;
  engine::VehicleConfig vehicle;  // size_m frames the cameras and scales the mesh (see below)
  std::filesystem::path mesh_path = default_mesh_path();
  // Multisampling: 0 or 1 = off; 4 smooths the vehicle's edges for report figures but about
  // doubles the render time on llvmpipe (the grid lines are antialiased either way).
  int msaa_samples = 0;
};

class SceneRenderer {
 public:
  // Creates the context, loads the mesh and builds the GPU buffers. The mesh is scaled per axis
  // about the body origin so that it spans vehicle.size_m, as the collision box does, and the
  // pictured vehicle meets the walls where the contacts are. Throws RenderError (ObjError for
  // the mesh, naming the file and line) with a one-line message.
  SceneRenderer(const SceneSetup& setup, int width_px, int height_px);
  ~SceneRenderer();
  SceneRenderer(SceneRenderer&&) noexcept;
  SceneRenderer& operator=(SceneRenderer&&) noexcept;
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  int width_px() const;
  int height_px() const;

  // One picture, rows top-down, opaque. Deterministic: the same input gives the same bytes.
  Image render(const SceneFrame& frame, CameraPreset camera);

  // Where a point in N lands in render(frame, camera)'s picture: x right, y down, origin at the
  // top-left corner, pixel (i, j) covering [i, i+1) x [j, j+1); nullopt when the point is not
  // in front of the camera's near plane.
  std::optional<Eigen::Vector2d> project(const SceneFrame& frame, CameraPreset camera,
                                         const Eigen::Vector3d& p_N_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvtune::render
