// Camera presets for the scene pictures and the pinhole maths shared by the GL draw and by
// SceneRenderer::project (so a test can check that a point lands where the maths says).
// World frame NED: D is down, so "up" on screen is -D except in the top view.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace auvtune::render {

constexpr int kMaxImageSidePx = 4096;  // width and height must each be in 1..kMaxImageSidePx

enum class CameraPreset {
  kIso,    // above, in front and to starboard of the vehicle, fixed in N (does not turn with it)
  kSide,   // from starboard looking along -E: N to the right, -D up; shows pitch
  kTop,    // from above looking along +D: N up, E to the right; shows yaw
  kChase,  // behind and above, turning with the vehicle's yaw only
};

// "iso", "side", "top", "chase"; nullopt for anything else.
std::optional<CameraPreset> parse_camera(std::string_view name);

// "WxH" with each side a whole number in 1..kMaxImageSidePx; throws std::invalid_argument whose
// message starts with `flag` and names the range ("--size 12x 12 is not WxH; valid: ...").
std::pair<int, int> parse_size(const std::string& flag, const std::string& text);
const char* to_string(CameraPreset preset);

struct Camera {
  Eigen::Vector3d eye_N_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_N_m = Eigen::Vector3d::UnitX();
  Eigen::Vector3d up_N = -Eigen::Vector3d::UnitZ();  // screen up, unit, not along the view
  double fov_y_rad = 0.7;
  double near_m = 0.05;
  double far_m = 200.0;
};

// The preset's camera looking at the vehicle at p_N_m. Distances scale with the vehicle's
// collision box so that it fills about half the picture height whatever its size.
Camera make_camera(CameraPreset preset, const Eigen::Quaterniond& q_NB,
                   const Eigen::Vector3d& p_N_m, const Eigen::Vector3d& vehicle_size_m);

// N to GL eye coordinates (x right, y up, looking along -z); a right-handed rigid motion, as
// NED is right-handed.
Eigen::Matrix4d view_from_N(const Camera& cam);
// GL perspective projection to clip coordinates, depth -1..1 between near and far.
Eigen::Matrix4d clip_from_view(const Camera& cam, double aspect);

// Pixel coordinates (x right, y down, origin at the top-left corner of the picture; pixel
// (i, j) covers [i, i+1) x [j, j+1)) of a point in N; nullopt when it is not in front of the
// near plane. Points outside the picture still get coordinates.
std::optional<Eigen::Vector2d> project_to_pixels(const Eigen::Matrix4d& clip_from_N, int width_px,
                                                 int height_px, const Eigen::Vector3d& p_N_m,
                                                 double near_m);

}  // namespace auvtune::render
