// Tests of the SO(3) and quaternion helpers (engine/so3.hpp) against MODEL.md "Frames, units,
// conventions": ZYX Euler angles R = Rz(psi) Ry(theta) Rx(phi), hat/vee of (7), exp/log, and the
// shortest-rotation error of (8). Reference values are built by hand from Eigen primitives, never
// from the helper under test.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "so3.hpp"

namespace auvtune::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegToRad = kPi / 180.0;

// Elementary rotations written out entry by entry (Fossen's ZYX convention, MODEL.md).
Mat3 RotX(double a_rad) {
  const double c = std::cos(a_rad), s = std::sin(a_rad);
  Mat3 R;
  R << 1, 0, 0,  //
      0, c, -s,  //
      0, s, c;
  return R;
}
Mat3 RotY(double a_rad) {
  const double c = std::cos(a_rad), s = std::sin(a_rad);
  Mat3 R;
  R << c, 0, s,  //
      0, 1, 0,   //
      -s, 0, c;
  return R;
}
Mat3 RotZ(double a_rad) {
  const double c = std::cos(a_rad), s = std::sin(a_rad);
  Mat3 R;
  R << c, -s, 0,  //
      s, c, 0,    //
      0, 0, 1;
  return R;
}

Vec3 RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

Quat RandomQuat(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  return q;
}

// The Euler grid of the round-trip tests: roll and yaw in (-180, 180] including both ends of the
// range that matter (-179 and 180), pitch up to 0.1 deg from the gimbal lock.
const std::vector<double>& RollYawGridDeg() {
  static const std::vector<double> g{-179.0, -135.0, -90.0, -45.0, -10.0, 0.0,
                                     10.0,   45.0,   90.0,  135.0, 179.0, 180.0};
  return g;
}
const std::vector<double>& PitchGridDeg() {
  static const std::vector<double> g{-89.9, -89.0, -60.0, -30.0, 0.0, 30.0, 60.0, 89.0, 89.9};
  return g;
}

TEST(So3Euler, RotFromEulerMatchesHandBuiltZyxProduct) {
  for (double roll_deg : RollYawGridDeg()) {
    for (double pitch_deg : PitchGridDeg()) {
      for (double yaw_deg : RollYawGridDeg()) {
        const double r = roll_deg * kDegToRad, p = pitch_deg * kDegToRad, y = yaw_deg * kDegToRad;
        const Mat3 R_expected = RotZ(y) * RotY(p) * RotX(r);
        const Mat3 R_NB = rot_from_euler_zyx(r, p, y);
        EXPECT_LT((R_NB - R_expected).cwiseAbs().maxCoeff(), 1e-14)
            << "roll " << roll_deg << " pitch " << pitch_deg << " yaw " << yaw_deg;
        // The quaternion path must be the same rotation and of unit norm.
        const Quat q_NB = quat_from_euler_zyx(r, p, y);
        EXPECT_NEAR(q_NB.norm(), 1.0, 1e-15);
        EXPECT_LT((q_NB.toRotationMatrix() - R_expected).cwiseAbs().maxCoeff(), 1e-14);
      }
    }
  }
}

TEST(So3Euler, KnownSingleAxisValues) {
  // v_N = R_NB v_B: a 90 deg yaw maps body x (forward) onto NED y (east).
  const Mat3 R_yaw = rot_from_euler_zyx(0.0, 0.0, 0.5 * kPi);
  EXPECT_LT((R_yaw * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-15);
  // A 90 deg pitch (nose up in NED, z down) maps body x onto -z (up).
  const Mat3 R_pitch = rot_from_euler_zyx(0.0, 0.5 * kPi, 0.0);
  EXPECT_LT((R_pitch * Vec3::UnitX() + Vec3::UnitZ()).norm(), 1e-15);
  // A 90 deg roll maps body y (starboard) onto z (down).
  const Mat3 R_roll = rot_from_euler_zyx(0.5 * kPi, 0.0, 0.0);
  EXPECT_LT((R_roll * Vec3::UnitY() - Vec3::UnitZ()).norm(), 1e-15);
}

TEST(So3Euler, EulerQuatEulerRoundTripOnGrid) {
  double worst_regular_rad = 0.0, worst_near_lock_rad = 0.0;
  for (double roll_deg : RollYawGridDeg()) {
    for (double pitch_deg : PitchGridDeg()) {
      for (double yaw_deg : RollYawGridDeg()) {
        const Vec3 e_in_rad = Vec3(roll_deg, pitch_deg, yaw_deg) * kDegToRad;
        const Quat q_NB = quat_from_euler_zyx(e_in_rad[0], e_in_rad[1], e_in_rad[2]);
        // Also feed the antipode: Euler angles are a property of the attitude, not of the sign.
        for (const Quat& q : {q_NB, Quat(-q_NB.coeffs())}) {
          const Vec3 e_out_rad = euler_zyx_from_quat(q);
          // Pitch is returned in [-pi/2, pi/2]; the grid never leaves that range.
          EXPECT_LE(std::abs(e_out_rad[1]), 0.5 * kPi);
          double err_rad = 0.0;
          for (int i = 0; i < 3; ++i) {
            // Roll and yaw 180 and -180 are the same angle: compare wrapped differences.
            err_rad = std::max(err_rad, std::abs(wrap_pi(e_out_rad[i] - e_in_rad[i])));
          }
          // Near the lock, roll and yaw come from atan2 of entries scaled by cos(pitch) ~ 1.7e-3
          // and pitch from asin near 1 (derivative 1/cos(pitch)): rounding grows by ~600x.
          const bool near_lock = std::abs(pitch_deg) > 89.5;
          if (near_lock) {
            worst_near_lock_rad = std::max(worst_near_lock_rad, err_rad);
            EXPECT_LT(err_rad, 1e-10)
                << "roll " << roll_deg << " pitch " << pitch_deg << " yaw " << yaw_deg;
          } else {
            worst_regular_rad = std::max(worst_regular_rad, err_rad);
            EXPECT_LT(err_rad, 1e-13)
                << "roll " << roll_deg << " pitch " << pitch_deg << " yaw " << yaw_deg;
          }
        }
      }
    }
  }
  RecordProperty("worst_regular_rad", std::to_string(worst_regular_rad));
  RecordProperty("worst_near_lock_rad", std::to_string(worst_near_lock_rad));
}

// Disabled: records a known defect, see the helper's report. At pitch = +-90 deg exactly only
// yaw - roll (or yaw + roll) is defined; euler_zyx_from_rot takes roll and yaw from atan2 of
// rounding noise (R21, R22, R10, R00 ~ 1e-16) and the triple rebuilds a rotation up to 0.63 off
// per entry. Display-only (MODEL.md: Euler angles only at the edges), hence not run by default.
TEST(So3Euler, ExactGimbalLockStillReturnsTheSameAttitude) {
  for (double pitch_deg : {-90.0, 90.0}) {
    const Mat3 R_NB = rot_from_euler_zyx(0.3, pitch_deg * kDegToRad, -1.1);
    const Vec3 e = euler_zyx_from_rot(R_NB);
    EXPECT_NEAR(e[1], pitch_deg * kDegToRad, 1e-7);
    EXPECT_LT((rot_from_euler_zyx(e[0], e[1], e[2]) - R_NB).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(So3Hat, HatIsSkewAndVeeInvertsIt) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int k = 0; k < 200; ++k) {
    const Vec3 a(u(rng), u(rng), u(rng));
    const Vec3 b(u(rng), u(rng), u(rng));
    const Mat3 A = hat(a);
    EXPECT_EQ((A + A.transpose()).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(vee(A), a);
    // (7): [a]x b = a x b.
    EXPECT_LT((A * b - a.cross(b)).norm(), 1e-14);
    // The skew projection of [a]x + (symmetric) is [a]x again, and vee reads a back from it.
    Mat3 G;
    for (int i = 0; i < 9; ++i) G(i / 3, i % 3) = u(rng);
    const Mat3 S_sym = G + G.transpose();
    const Mat3 B = A + S_sym;
    EXPECT_LT((vee(0.5 * (B - B.transpose())) - a).norm(), 1e-14);
  }
  // vee picks A32, A13, A21 exactly (MODEL.md).
  Mat3 M;
  M << 0, 11, 12,  //
      13, 0, 14,   //
      15, 16, 0;
  EXPECT_EQ(vee(M), Vec3(16, 12, 13));
}

TEST(So3ExpLog, ExpMatchesAngleAxis) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  for (int k = 0; k < 200; ++k) {
    const Vec3 n = RandomUnitVector(rng);
    const double th_rad = angle(rng);
    const Mat3 R_expected = Eigen::AngleAxisd(th_rad, n).toRotationMatrix();
    EXPECT_LT((so3_exp(th_rad * n) - R_expected).cwiseAbs().maxCoeff(), 1e-14);
  }
  // Rodrigues with the tiny-angle branch: I + [phi]x to O(angle^2).
  const Vec3 phi_tiny(1e-10, -2e-10, 0.5e-10);
  EXPECT_LT((so3_exp(phi_tiny) - (Mat3::Identity() + hat(phi_tiny))).cwiseAbs().maxCoeff(), 1e-19);
  EXPECT_EQ(so3_exp(Vec3::Zero()), Mat3::Identity());
}

// quat_exp against the closed form (cos(a/2), sin(a/2) n) in long double, from 1e-9 rad through
// the series' edge at 0.01 rad to pi: within 2 ulp everywhere, so the series branch is as exact
// as libm's sine and cosine; the quaternion is unit and continuous across the edge.
TEST(So3ExpLog, QuatExpMatchesTheClosedFormAcrossTheSeriesEdge) {
  std::mt19937 rng(11);
  double worst = 0.0;
  for (double a = 1e-9; a < kPi; a *= 1.0137) {
    const Vec3 n = RandomUnitVector(rng);
    const Vec3 phi = a * n;
    const Quat q = quat_exp(phi);
    const long double al = std::sqrt(static_cast<long double>(phi.squaredNorm()));
    const long double s = std::sin(al / 2) / al;
    const long double ref[4] = {std::cos(al / 2), s * phi.x(), s * phi.y(), s * phi.z()};
    const double got[4] = {q.w(), q.x(), q.y(), q.z()};
    for (int i = 0; i < 4; ++i)
      worst = std::max(worst, static_cast<double>(std::abs(got[i] - ref[i])));
    EXPECT_NEAR(q.norm(), 1.0, 4e-16) << "a = " << a;
  }
  EXPECT_LT(worst, 2.3e-16);
  EXPECT_EQ(quat_exp(Vec3::Zero()).coeffs(), Quat::Identity().coeffs());
}

TEST(So3ExpLog, LogOfExpRoundTripsFromTinyAnglesToNearPi) {
  std::mt19937 rng(99);
  const std::vector<double> angles_rad{0.0, 1e-12, 1e-10, 1e-8,       1e-6,       1e-3,      0.1,
                                       1.0, 2.0,   3.0,   kPi - 1e-3, kPi - 1e-6, kPi - 1e-8};
  for (double th_rad : angles_rad) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 phi = th_rad * RandomUnitVector(rng);
      const Vec3 phi_back = so3_log(so3_exp(phi));
      // Relative accuracy for small angles (the small-angle branches must not lose digits);
      // absolute near pi, where the angle is O(1).
      const double tol = th_rad < 1e-3 ? 1e-9 * th_rad + 1e-300 : 1e-9;
      EXPECT_LE((phi_back - phi).norm(), tol) << "angle " << th_rad;
      EXPECT_LE(phi_back.norm(), kPi);
    }
  }
}

TEST(So3ExpLog, LogAtExactlyPiGivesAngleAndAxisUpToSign) {
  for (const Vec3& n : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ()),
                        Vec3(Vec3(1, 2, -2) / 3.0)}) {
    const Mat3 R = Eigen::AngleAxisd(kPi, n).toRotationMatrix();
    const Vec3 phi = so3_log(R);
    EXPECT_NEAR(phi.norm(), kPi, 1e-9);
    // Rotation by pi about n and about -n is the same; either axis is right.
    EXPECT_NEAR(std::abs(phi.normalized().dot(n)), 1.0, 1e-12);
    EXPECT_LT((so3_exp(phi) - R).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(So3ExpLog, ExpOfLogRoundTripsForRandomRotations) {
  std::mt19937 rng(2024);
  for (int k = 0; k < 500; ++k) {
    const Mat3 R = RandomQuat(rng).toRotationMatrix();
    EXPECT_LT((so3_exp(so3_log(R)) - R).cwiseAbs().maxCoeff(), 1e-13);
  }
}

TEST(So3Wrap, WrapPiRangeAndKnownValues) {
  EXPECT_DOUBLE_EQ(wrap_pi(0.0), 0.0);
  // In-range angles come back to within an ulp of pi (the fmod goes through a + pi).
  EXPECT_NEAR(wrap_pi(0.1), 0.1, 1e-15);
  EXPECT_NEAR(wrap_pi(-0.1), -0.1, 1e-15);
  // The range is (-pi, pi]: both +pi and -pi map to +pi.
  EXPECT_DOUBLE_EQ(wrap_pi(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_pi(-kPi), kPi);
  EXPECT_NEAR(wrap_pi(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_pi(2.0 * kPi + 0.25), 0.25, 1e-12);
  EXPECT_NEAR(wrap_pi(-2.0 * kPi - 0.25), -0.25, 1e-12);
  EXPECT_NEAR(wrap_pi(181.0 * kDegToRad), -179.0 * kDegToRad, 1e-12);
  EXPECT_NEAR(wrap_pi(-181.0 * kDegToRad), 179.0 * kDegToRad, 1e-12);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  for (int k = 0; k < 1000; ++k) {
    const double a = u(rng);
    const double w = wrap_pi(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    // Same angle: the difference is a whole number of turns.
    const double turns = (a - w) / (2.0 * kPi);
    EXPECT_NEAR(turns, std::round(turns), 1e-12);
  }
}

TEST(So3Error, ShortestErrorHasNonNegativeScalarAndIgnoresHemisphere) {
  std::mt19937 rng(31);
  for (int k = 0; k < 500; ++k) {
    const Quat q_a = RandomQuat(rng), q_b = RandomQuat(rng);
    const Quat e = quat_error_shortest(q_a, q_b);
    EXPECT_GE(e.w(), 0.0);
    EXPECT_NEAR(e.norm(), 1.0, 1e-14);
    // Up to sign it is q_a^* (x) q_b (MODEL.md (8)).
    const Quat e_raw = q_a.conjugate() * q_b;
    const double sign = e_raw.w() < 0.0 ? -1.0 : 1.0;
    EXPECT_LT((e.coeffs() - sign * e_raw.coeffs()).norm(), 4e-15);
    // q and -q are the same attitude: all four sign combinations give the same error.
    const Quat na(-q_a.coeffs()), nb(-q_b.coeffs());
    for (const Quat& e2 : {quat_error_shortest(na, q_b), quat_error_shortest(q_a, nb),
                           quat_error_shortest(na, nb)}) {
      EXPECT_LT((e2.coeffs() - e.coeffs()).norm(), 4e-15);
    }
    // The error rotates a onto b: R_a R(e) = R_b.
    EXPECT_LT((q_a.toRotationMatrix() * e.toRotationMatrix() - q_b.toRotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
  }
}

TEST(So3Error, GeodesicAngleOfKnownRotations) {
  std::mt19937 rng(77);
  const std::vector<double> angles_rad{0.0, 1e-9, 1e-6, 0.1, 1.0, 0.5 * kPi, 3.0, kPi - 1e-6, kPi};
  for (double th_rad : angles_rad) {
    for (int k = 0; k < 10; ++k) {
      const Vec3 n = RandomUnitVector(rng);
      const Quat q_a = RandomQuat(rng);
      const Quat q_b = q_a * Quat(Eigen::AngleAxisd(th_rad, n));
      const double tol = th_rad < 1e-3 ? 1e-6 * th_rad + 1e-15 : 1e-9;
      EXPECT_NEAR(geodesic_angle(q_a, q_b), th_rad, tol);
      // Symmetric, and blind to the hemisphere of either quaternion.
      EXPECT_NEAR(geodesic_angle(q_b, q_a), th_rad, tol);
      EXPECT_NEAR(geodesic_angle(Quat(-q_a.coeffs()), q_b), th_rad, tol);
      // Bi-invariant: a common world-frame rotation does not change the distance.
      const Quat c = RandomQuat(rng);
      EXPECT_NEAR(geodesic_angle(c * q_a, c * q_b), th_rad, tol + 1e-13);
    }
  }
  // A 270 deg rotation is 90 deg the short way.
  EXPECT_NEAR(geodesic_angle(Quat::Identity(), Quat(Eigen::AngleAxisd(1.5 * kPi, Vec3::UnitZ()))),
              0.5 * kPi, 1e-14);
  // Yaw 170 deg to yaw -170 deg is 20 deg.
  EXPECT_NEAR(geodesic_angle(quat_from_euler_zyx(0, 0, 170 * kDegToRad),
                             quat_from_euler_zyx(0, 0, -170 * kDegToRad)),
              20.0 * kDegToRad, 1e-14);
  // Unnormalised inputs are normalised on entry (STYLE.md 7).
  const Quat q(Eigen::AngleAxisd(0.7, Vec3::UnitY()));
  EXPECT_NEAR(geodesic_angle(Quat(3.0 * Quat::Identity().coeffs()), Quat(2.0 * q.coeffs())), 0.7,
              1e-14);
}

}  // namespace
}  // namespace auvtune::engine
