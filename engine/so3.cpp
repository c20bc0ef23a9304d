#include "so3.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace auvtune::engine {

Mat3 hat(const Vec3& a) {
  Mat3 A;
  A << 0.0, -a.z(), a.y(),  //
      a.z(), 0.0, -a.x(),   //
      -a.y(), a.x(), 0.0;
  return A;
}

Vec3 vee(const Mat3& A) { return Vec3(A(2, 1), A(0, 2), A(1, 0)); }

Quat quat_from_euler_zyx(double roll_rad, double pitch_rad, double yaw_rad) {
  const double cr = std::cos(0.5 * roll_rad), sr = std::sin(0.5 * roll_rad);
  const double cp = std::cos(0.5 * pitch_rad), sp = std::sin(0.5 * pitch_rad);
  const double cy = std::cos(0.5 * yaw_rad), sy = std::sin(0.5 * yaw_rad);
  // q = qz(yaw) (x) qy(pitch) (x) qx(roll), expanded.
  return Quat(cr * cp * cy + sr * sp * sy,  //
              sr * cp * cy - cr * sp * sy,  //
              cr * sp * cy + sr * cp * sy,  //
              cr * cp * sy - sr * sp * cy);
}

Mat3 rot_from_euler_zyx(double roll_rad, double pitch_rad, double yaw_rad) {
  return quat_from_euler_zyx(roll_rad, pitch_rad, yaw_rad).toRotationMatrix();
}

namespace {
// ZYX angles from the entries of R that carry them. Pitch from atan2 keeps full precision near
// +-90 deg (asin does not); at the lock itself roll and yaw are not separable, so roll = 0
// and yaw takes the whole rotation about the vertical (R01 = -sin(yaw), R11 = cos(yaw)).
Vec3 euler_from_entries(double r00, double r10, double r20, double r21, double r22, double r01,
                        double r11) {
  const double cos_pitch = std::sqrt(r00 * r00 + r10 * r10);  // |.| <= 1: no hypot needed
  const double pitch = std::atan2(-r20, cos_pitch);
  if (cos_pitch < 1e-12) return Vec3(0.0, pitch, std::atan2(-r01, r11));
  return Vec3(std::atan2(r21, r22), pitch, std::atan2(r10, r00));
}
}  // namespace

Vec3 euler_zyx_from_rot(const Mat3& R) {
  return euler_from_entries(R(0, 0), R(1, 0), R(2, 0), R(2, 1), R(2, 2), R(0, 1), R(1, 1));
}

Vec3 euler_zyx_from_quat(const Quat& q_NB) {
  // The entries written in q directly (a hot path of every sample). The state's quaternion is
  // unit after every step; normalise only what is not.
  const double n2 = q_NB.squaredNorm();
  const Quat q = std::abs(n2 - 1.0) < 1e-12 ? q_NB : q_NB.normalized();
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  return euler_from_entries(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z),
                            2.0 * (x * z - w * y), 2.0 * (y * z + w * x),
                            1.0 - 2.0 * (x * x + y * y), 2.0 * (x * y - w * z),
                            1.0 - 2.0 * (x * x + z * z));
}

Mat3 so3_exp(const Vec3& phi_rad) {
  const double angle = phi_rad.norm();
  if (angle < 1e-9) return Mat3::Identity() + hat(phi_rad);  // error O(angle^2)
  return Eigen::AngleAxisd(angle, phi_rad / angle).toRotationMatrix();
}

Quat quat_exp(const Vec3& phi_rad) {
  const double a2 = phi_rad.squaredNorm();
  if (a2 < 1e-4) {
    // Below a = 0.01 rad the Taylor series to a^6, sin(a/2)/a = 1/2 - a^2/48 + a^4/3840 -
    // a^6/645120 and cos(a/2) = 1 - a^2/8 + a^4/384 - a^6/46080, leave out less than 1e-23: exact
    // to double precision, with no sqrt, sin or cos. The sensors' attitude noise (PLANT.md 5,
    // sigma about 1e-3 rad) draws one of these per control sample.
    const double half_sinc = 0.5 - a2 * (1.0 / 48.0 - a2 * (1.0 / 3840.0 - a2 * (1.0 / 645120.0)));
    const double c = 1.0 - a2 * (1.0 / 8.0 - a2 * (1.0 / 384.0 - a2 * (1.0 / 46080.0)));
    const Vec3 u = half_sinc * phi_rad;
    return Quat(c, u.x(), u.y(), u.z());
  }
  const double angle = std::sqrt(a2);
  const Vec3 u = (std::sin(0.5 * angle) / angle) * phi_rad;
  return Quat(std::cos(0.5 * angle), u.x(), u.y(), u.z());
}

Vec3 so3_log(const Mat3& R) {
  Quat q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec() / q.w();  // small-angle branch: angle ~ 2 s / w
  const double angle = 2.0 * std::atan2(s, q.w());
  return angle / s * q.vec();
}

double wrap_pi_far(double a) {
  const double two_pi = 2.0 * std::numbers::pi;
  // Differences of wrapped angles lie within one turn: no fmod needed there.
  if (a > std::numbers::pi && a <= 3.0 * std::numbers::pi) return a - two_pi;
  if (a > -3.0 * std::numbers::pi && a <= -std::numbers::pi) return a + two_pi;
  a = std::fmod(a + std::numbers::pi, two_pi);
  if (a <= 0.0) a += two_pi;
  return a - std::numbers::pi;
}

Quat quat_error_shortest(const Quat& q_a, const Quat& q_b) {
  Quat e = q_a.conjugate() * q_b;
  if (e.w() < 0.0) e.coeffs() = -e.coeffs();
  return e;
}

double geodesic_angle(const Quat& q_a, const Quat& q_b) {
  // 2 acos(|w|) written with atan2, which keeps full precision at small angles; atan2 needs no
  // normalised input, so neither quaternion is normalised here.
  const Quat e = q_a.conjugate() * q_b;
  return 2.0 * std::atan2(e.vec().norm(), std::abs(e.w()));
}

}  // namespace auvtune::engine
