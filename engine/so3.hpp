// SO(3) and unit-quaternion helpers (MODEL.md "Frames, units, conventions").
// Quaternions are scalar-first [w, x, y, z] in meaning; Eigen stores them as (x, y, z, w).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <numbers>

namespace auvtune::engine {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// [a]x, so that hat(a) * b = a x b (paper (7)).
Mat3 hat(const Vec3& a);
// Inverse of hat on the skew part: vee(A) = [A32, A13, A21] (MODEL.md).
Vec3 vee(const Mat3& A);

// R_NB = Rz(yaw) Ry(pitch) Rx(roll) (Fossen's ZYX), angles in rad.
Quat quat_from_euler_zyx(double roll_rad, double pitch_rad, double yaw_rad);
Mat3 rot_from_euler_zyx(double roll_rad, double pitch_rad, double yaw_rad);
// Returns [roll, pitch, yaw] in rad with pitch in [-pi/2, pi/2]; only for display and metrics.
Vec3 euler_zyx_from_rot(const Mat3& R_NB);
Vec3 euler_zyx_from_quat(const Quat& q_NB);

// exp: so(3) -> SO(3) with a small-angle branch (Sophus habit: never divide by a tiny angle).
Mat3 so3_exp(const Vec3& phi_rad);
// log: SO(3) -> so(3), angle in [0, pi]. Goes through the quaternion so that angles near pi stay
// accurate (the trace formula loses precision there).
Vec3 so3_log(const Mat3& R);

// Wraps an angle to (-pi, pi]. The first test is the case of every metrics sample, inline.
double wrap_pi_far(double angle_rad);
inline double wrap_pi(double angle_rad) {
  if (angle_rad > -std::numbers::pi && angle_rad <= std::numbers::pi) return angle_rad;
  return wrap_pi_far(angle_rad);
}

// q_err = q_a^* (x) q_b, flipped to the hemisphere w >= 0 so that it encodes the shortest
// rotation; q and -q are the same attitude and must give the same error (MODEL.md (8)).
Quat quat_error_shortest(const Quat& q_a, const Quat& q_b);
// Geodesic angle between two attitudes: 2 acos(|w|) of the error quaternion, in [0, pi].
double geodesic_angle(const Quat& q_a, const Quat& q_b);

// R(q / |q|) v for a quaternion (qw, u) slightly off the unit sphere (RK4 stages drift by
// O(dt^5)): v + k (w (u x v) + u x (u x v)) with k = 2 / |q|^2 needs no square root and no
// matrix. R^T v is rotate_unnormalised(qw, -u, v). Inline: it runs in every RK4 stage.
inline Vec3 rotate_unnormalised(double qw, const Vec3& u, const Vec3& v) {
  const double k = 2.0 / (qw * qw + u.squaredNorm());
  const Vec3 uxv = u.cross(v);
  return v + k * (qw * uxv + u.cross(uxv));
}

// The unit quaternion of the rotation vector phi (exp of so(3) in quaternion form), with the
// small-angle branch.
Quat quat_exp(const Vec3& phi_rad);

}  // namespace auvtune::engine
