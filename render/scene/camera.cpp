#include "camera.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <numbers>

#include "so3.hpp"

namespace auvtune::render {

std::optional<CameraPreset> parse_camera(std::string_view name) {
  if (name == "iso") return CameraPreset::kIso;
  if (name == "side") return CameraPreset::kSide;
  if (name == "top") return CameraPreset::kTop;
  if (name == "chase") return CameraPreset::kChase;
  return std::nullopt;
}

const char* to_string(CameraPreset preset) {
  switch (preset) {
    case CameraPreset::kIso:
      return "iso";
    case CameraPreset::kSide:
      return "side";
    case CameraPreset::kTop:
      return "top";
    case CameraPreset::kChase:
      return "chase";
  }
  return "?";
}

Camera make_camera(CameraPreset preset, const Eigen::Quaterniond& q_NB,
                   const Eigen::Vector3d& p_N_m, const Eigen::Vector3d& vehicle_size_m) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  Camera cam;
  cam.fov_y_rad = 35.0 * kDeg;
  cam.target_N_m = p_N_m;
  // Distance at which the box diagonal spans `fill` of the picture height.
  const double diag_m = vehicle_size_m.norm();
  auto distance_for = [&](double fill) {
    return diag_m / (fill * 2.0 * std::tan(cam.fov_y_rad / 2));
  };
  const Eigen::Vector3d up_N = -Eigen::Vector3d::UnitZ();
  switch (preset) {
    case CameraPreset::kIso: {
      // 40 deg to starboard of north, 28 deg above the horizon.
      const double az = 40.0 * kDeg, el = 28.0 * kDeg;
      const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                -std::sin(el));
      cam.eye_N_m = p_N_m + distance_for(0.65) * dir;
      cam.up_N = up_N;
      break;
    }
    case CameraPreset::kSide:
      cam.eye_N_m = p_N_m + distance_for(0.65) * Eigen::Vector3d::UnitY();
      cam.up_N = up_N;
      break;
    case CameraPreset::kTop:
      cam.eye_N_m = p_N_m - distance_for(0.65) * Eigen::Vector3d::UnitZ();
      cam.up_N = Eigen::Vector3d::UnitX();
      break;
    case CameraPreset::kChase: {
      // Follows the ZYX yaw only, so roll and pitch stay readable against the horizon; at
      // +-90 deg pitch the yaw is whatever the ZYX decomposition gives.
      const double yaw = engine::euler_zyx_from_quat(q_NB).z();
      const double el = 22.0 * kDeg;
      const Eigen::Vector3d back(-std::cos(el) * std::cos(yaw), -std::cos(el) * std::sin(yaw),
                                 -std::sin(el));
      cam.eye_N_m = p_N_m + distance_for(0.55) * back;
      cam.up_N = up_N;
      break;
    }
  }
  return cam;
}

Eigen::Matrix4d view_from_N(const Camera& cam) {
  const Eigen::Vector3d f = (cam.target_N_m - cam.eye_N_m).normalized();
  const Eigen::Vector3d r = f.cross(cam.up_N).normalized();
  const Eigen::Vector3d u = r.cross(f);
  Eigen::Matrix4d V = Eigen::Matrix4d::Identity();
  V.block<1, 3>(0, 0) = r.transpose();
  V.block<1, 3>(1, 0) = u.transpose();
  V.block<1, 3>(2, 0) = -f.transpose();
  V.block<3, 1>(0, 3) = -V.block<3, 3>(0, 0) * cam.eye_N_m;
  return V;
}

Eigen::Matrix4d clip_from_view(const Camera& cam, double aspect) {
  const double t = 1.0 / std::tan(cam.fov_y_rad / 2);
  const double n = cam.near_m, f = cam.far_m;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = t / aspect;
  P(1, 1) = t;
  P(2, 2) = -(f + n) / (f - n);
  P(2, 3) = -2.0 * f * n / (f - n);
  P(3, 2) = -1.0;
  return P;
}

std::optional<Eigen::Vector2d> project_to_pixels(const Eigen::Matrix4d& clip_from_N, int width_px,
                                                 int height_px, const Eigen::Vector3d& p_N_m,
                                                 double near_m) {
  const Eigen::Vector4d c = clip_from_N * p_N_m.homogeneous();
  // w is the distance in front of the eye along the view axis.
  if (!(c.w() > near_m)) return std::nullopt;
  const double x_ndc = c.x() / c.w(), y_ndc = c.y() / c.w();
  // GL's viewport transform, then y flipped: GL rows go bottom-up, Image rows top-down.
  return Eigen::Vector2d((x_ndc + 1.0) * 0.5 * width_px, (1.0 - y_ndc) * 0.5 * height_px);
}

std::pair<int, int> parse_size(const std::string& flag, const std::string& text) {
  const std::string range = "; valid: WxH with each side a whole number in [1, " +
                            std::to_string(kMaxImageSidePx) + "]";
  const size_t x = text.find('x');
  auto side = [&](const std::string& s) {
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    // strtol alone would take a sign or leading white space ("12x 12").
    if (s.empty() || *end != '\0' || !std::isdigit(static_cast<unsigned char>(s[0])))
      throw std::invalid_argument(flag + " " + text + " is not WxH" + range);
    if (v < 1 || v > kMaxImageSidePx) throw std::invalid_argument(flag + " " + text + " is out of range" + range);
    return static_cast<int>(v);
  };
  if (x == std::string::npos) throw std::invalid_argument(flag + " " + text + " is not WxH" + range);
  return {side(text.substr(0, x)), side(text.substr(x + 1))};
}

}  // namespace auvtune::render
