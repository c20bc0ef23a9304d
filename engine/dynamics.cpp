#include "dynamics.hpp"

#include <cmath>

namespace auvtune::engine {
namespace {

// Packed state for the RK4 arithmetic: [p_N(3), v_B(3), q(w, x, y, z)(4), w_B(3)].
using Packed = Eigen::Matrix<double, 13, 1>;

Packed pack(const RigidBodyState& x) {
  Packed s;
  s << x.p_N_m, x.v_B_mps, x.q_NB.w(), x.q_NB.x(), x.q_NB.y(), x.q_NB.z(), x.w_B_radps;
  return s;
}

RigidBodyState unpack(const Packed& s) {
  RigidBodyState x;
  x.p_N_m = s.segment<3>(0);
  x.v_B_mps = s.segment<3>(3);
  x.q_NB = Quat(s[6], s[7], s[8], s[9]);
  x.w_B_radps = s.segment<3>(10);
  return x;
}

// R(q / |q|) v for a quaternion slightly off the unit sphere (RK4 stages drift by O(dt^5)):
// v + k (w (u x v) + u x (u x v)) with k = 2 / |q|^2 needs no square root and no matrix.
Vec3 rotate_unnormalised(double qw, const Vec3& u, const Vec3& v) {
  const double k = 2.0 / (qw * qw + u.squaredNorm());
  const Vec3 uxv = u.cross(v);
  return v + k * (qw * uxv + u.cross(uxv));
}

Packed derivative(const VehicleConfig& veh, const Vec3& inv_I, const Packed& s,
                  const BodyWrench& actuator, const ContactSet* contacts,
                  const ContactConfig& cp) {
  const Vec3 v = s.segment<3>(3);
  const Vec3 w = s.segment<3>(10);
  const double qw = s[6];
  const Vec3 qv = s.segment<3>(7);

  Vec3 force = actuator.f_B_N + drag_force_B(veh, v);
  Vec3 torque = actuator.tau_B_Nm + disturbance_torque_B(veh, w);
  if (contacts && contacts->count > 0) {
    RigidBodyState x;
    x.p_N_m = s.segment<3>(0);
    x.v_B_mps = v;
    x.q_NB = Quat(qw, qv.x(), qv.y(), qv.z()).normalized();
    x.w_B_radps = w;
    const BodyWrench c = contact_wrench_B(*contacts, cp, x);
    force += c.f_B_N;
    torque += c.tau_B_Nm;
  }

  const Vec3& I = veh.inertia_kgm2;
  Packed d;
  d.segment<3>(0) = rotate_unnormalised(qw, qv, v);             // dp_N/dt = R v
  d.segment<3>(3) = force * (1.0 / veh.mass_kg) - w.cross(v);  // (4), X-bar = 0
  // dq/dt = 1/2 q (x) [0, w]: scalar -1/2 u.w, vector 1/2 (qw w + u x w)
  d[6] = -0.5 * qv.dot(w);
  d.segment<3>(7) = 0.5 * (qw * w + qv.cross(w));
  d.segment<3>(10) = (torque - w.cross(I.cwiseProduct(w))).cwiseProduct(inv_I);  // (5)
  return d;
}

}  // namespace

Vec3 disturbance_torque_B(const VehicleConfig& v, const Vec3& w) {
  return -(v.damping_quadratic_Nms2.cwiseProduct(w.cwiseAbs().cwiseProduct(w)) +
           v.damping_linear_Nms.cwiseProduct(w));
}

Vec3 drag_force_B(const VehicleConfig& v, const Vec3& vel) {
  return -(v.drag_linear_Nspm.cwiseProduct(vel) +
           v.drag_quadratic_Ns2pm2.cwiseProduct(vel.cwiseAbs().cwiseProduct(vel)));
}

Vec3 surge_force_B(const VehicleConfig& v, double u_d, double u) {
  const double hold = v.drag_linear_Nspm.x() * u_d + v.drag_quadratic_Ns2pm2.x() * std::abs(u_d) * u_d;
  return Vec3(hold + v.surge_gain_Nspm * (u_d - u), 0.0, 0.0);
}

BodyWrench contact_wrench_B(const ContactSet& contacts, const ContactConfig& cp,
                            const RigidBodyState& x) {
  BodyWrench out;
  const Mat3 R_NB = x.q_NB.toRotationMatrix();
  for (int i = 0; i < contacts.count; ++i) {
    const ContactPoint& c = contacts.points[i];
    const Vec3 p_N = x.p_N_m + R_NB * c.r_B_m;
    const double depth = c.depth0_m - c.n_N.dot(p_N - c.p0_N_m);
    if (depth <= 0.0) continue;
    const Vec3 vel_N = R_NB * (x.v_B_mps + x.w_B_radps.cross(c.r_B_m));
    const double vn = c.n_N.dot(vel_N);  // > 0 leaving the wall
    // Normal force never pulls (no adhesion): Hunt-Crossley would too, this is its linear form.
    const double fn = std::max(0.0, cp.stiffness_Npm * depth - cp.damping_Nspm * vn);
    const Vec3 vt = vel_N - vn * c.n_N;
    // Coulomb friction, regularised below friction_speed so that it has no discontinuity.
    const Vec3 ft = -cp.friction * fn * vt / std::sqrt(vt.squaredNorm() +
                                                       cp.friction_speed_mps * cp.friction_speed_mps);
    const Vec3 f_B = R_NB.transpose() * (fn * c.n_N + ft);
    out.f_B_N += f_B;
    out.tau_B_Nm += c.r_B_m.cross(f_B);
  }
  return out;
}

RigidBodyState rk4_step(const VehicleConfig& veh, const RigidBodyState& x,
                        const BodyWrench& actuator, const ContactSet* contacts,
                        const ContactConfig& cp, double h) {
  const Vec3 inv_I = veh.inertia_kgm2.cwiseInverse();
  const Packed s0 = pack(x);
  const Packed k1 = derivative(veh, inv_I, s0, actuator, contacts, cp);
  const Packed k2 = derivative(veh, inv_I, s0 + 0.5 * h * k1, actuator, contacts, cp);
  const Packed k3 = derivative(veh, inv_I, s0 + 0.5 * h * k2, actuator, contacts, cp);
  const Packed k4 = derivative(veh, inv_I, s0 + h * k3, actuator, contacts, cp);
  RigidBodyState out = unpack(s0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
  out.q_NB.normalize();
  return out;
}

double kinetic_energy_J(const VehicleConfig& veh, const RigidBodyState& x) {
  return 0.5 * veh.mass_kg * x.v_B_mps.squaredNorm() +
         0.5 * x.w_B_radps.dot(veh.inertia_kgm2.cwiseProduct(x.w_B_radps));
}

}  // namespace auvtune::engine
