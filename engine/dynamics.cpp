#include "dynamics.hpp"

#include <cmath>

#include "plant.hpp"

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

// The contact springs at a stage's state (the packed state, its quaternion normalised). Out of
// line: most steps have no contact, and inlined it crowded the derivatives' registers.
__attribute__((noinline)) void add_contact_wrench(const Packed& s, const ContactSet& contacts,
                                                  const ContactConfig& cp, Vec3& force,
                                                  Vec3& torque) {
  RigidBodyState x;
  x.p_N_m = s.segment<3>(0);
  x.v_B_mps = s.segment<3>(3);
  x.q_NB = Quat(s[6], s[7], s[8], s[9]).normalized();
  x.w_B_radps = s.segment<3>(10);
  const BodyWrench c = contact_wrench_B(contacts, cp, x);
  force += c.f_B_N;
  torque += c.tau_B_Nm;
}

// MODEL.md's derivative on the packed layout, one component at a time. Each line is the
// operation sequence of the Eigen expressions it replaced (drag_force_B, disturbance_torque_B,
// rotate_unnormalised, (4), (5), dq/dt), in the same order, so the result is the same to the
// bit. Written out, and without GCC's SLP packets, it takes 237 instructions a call instead of
// 263: two-wide packets on three-vectors spend about as much in shuffles as they save. Reductions
// keep Eigen's order (x + y) + z. a - b is a + (-b) exactly, so -(..) added is a subtraction.
struct PaperStepConstants {
  double inv_mass;      // 1 / M
  double inv_I[3];      // 1 / I per axis
};

__attribute__((optimize("no-tree-slp-vectorize"))) void paper_derivative(
    const VehicleConfig& veh, const PaperStepConstants& k, const double* s,
    const BodyWrench& actuator, const ContactSet* contacts, const ContactConfig& cp, double* d) {
  const double vx = s[3], vy = s[4], vz = s[5];
  const double qw = s[6], ux = s[7], uy = s[8], uz = s[9];
  const double wx = s[10], wy = s[11], wz = s[12];
  const Vec3& Dl = veh.drag_linear_Nspm;
  const Vec3& Dq = veh.drag_quadratic_Ns2pm2;
  const Vec3& a = veh.damping_quadratic_Nms2;
  const Vec3& b = veh.damping_linear_Nms;
  double fx = actuator.f_B_N.x() - (Dl.x() * vx + Dq.x() * (std::abs(vx) * vx));
  double fy = actuator.f_B_N.y() - (Dl.y() * vy + Dq.y() * (std::abs(vy) * vy));
  double fz = actuator.f_B_N.z() - (Dl.z() * vz + Dq.z() * (std::abs(vz) * vz));
  double tx = actuator.tau_B_Nm.x() - (a.x() * (std::abs(wx) * wx) + b.x() * wx);
  double ty = actuator.tau_B_Nm.y() - (a.y() * (std::abs(wy) * wy) + b.y() * wy);
  double tz = actuator.tau_B_Nm.z() - (a.z() * (std::abs(wz) * wz) + b.z() * wz);
  if (contacts && contacts->count > 0) {
    Vec3 force(fx, fy, fz), torque(tx, ty, tz);
    add_contact_wrench(Eigen::Map<const Packed>(s), *contacts, cp, force, torque);
    fx = force.x(), fy = force.y(), fz = force.z();
    tx = torque.x(), ty = torque.y(), tz = torque.z();
  }
  // dp_N/dt = R v by rotate_unnormalised: v + k (qw (u x v) + u x (u x v)), k = 2 / |q|^2.
  const double kq = 2.0 / (qw * qw + ((ux * ux + uy * uy) + uz * uz));
  const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
  d[0] = vx + kq * (qw * cx + (uy * cz - uz * cy));
  d[1] = vy + kq * (qw * cy + (uz * cx - ux * cz));
  d[2] = vz + kq * (qw * cz + (ux * cy - uy * cx));
  // (4), X-bar = 0: F / M - w x v.
  d[3] = fx * k.inv_mass - (wy * vz - wz * vy);
  d[4] = fy * k.inv_mass - (wz * vx - wx * vz);
  d[5] = fz * k.inv_mass - (wx * vy - wy * vx);
  // dq/dt = 1/2 q (x) [0, w]: scalar -1/2 u.w, vector 1/2 (qw w + u x w).
  d[6] = -0.5 * ((ux * wx + uy * wy) + uz * wz);
  d[7] = 0.5 * (qw * wx + (uy * wz - uz * wy));
  d[8] = 0.5 * (qw * wy + (uz * wx - ux * wz));
  d[9] = 0.5 * (qw * wz + (ux * wy - uy * wx));
  // (5): (T - w x (I w)) / I.
  const Vec3& I = veh.inertia_kgm2;
  const double hx = I.x() * wx, hy = I.y() * wy, hz = I.z() * wz;
  d[10] = (tx - (wy * hz - wz * hy)) * k.inv_I[0];
  d[11] = (ty - (wz * hx - wx * hz)) * k.inv_I[1];
  d[12] = (tz - (wx * hy - wy * hx)) * k.inv_I[2];
}

// PLANT.md 1-4: MODEL.md's equations with hydrostatics, the current (drag on v_r), the
// disturbance torque and added mass. Kept apart from `derivative` so that a run with these parts
// off computes exactly what it did before they existed. The parts that are on are template
// arguments: rk4_step picks the instance once per step, so a stage neither tests the config
// nor pays for a part that is off.
template <bool kCurrent, bool kHydrostatics, bool kAddedMass>
__attribute__((optimize("no-tree-slp-vectorize"))) Packed derivative_plant(const VehicleConfig& veh, const Vec3& inv_I, const Packed& s,
                        const BodyWrench& actuator, const ContactSet* contacts,
                        const ContactConfig& cp, const PlantStep& ps, const Vec3& tau_wave_B,
                        const Vec3& inv_mass, const Vec3& inv_inertia) {
  const PlantConfig& pc = *ps.plant;
  const Vec3 v = s.segment<3>(3);
  const Vec3 w = s.segment<3>(10);
  const double qw = s[6];
  const Vec3 qv = s.segment<3>(7);

  // R^T v_c: the current seen from the body (the conjugate rotates NED into body).
  const Vec3 vc_B = kCurrent ? rotate_unnormalised(qw, -qv, ps.v_c_N_mps) : Vec3::Zero();
  const Vec3 v_r = v - vc_B;
  Vec3 force = actuator.f_B_N + drag_force_B(veh, v_r);
  Vec3 torque = actuator.tau_B_Nm + disturbance_torque_B(veh, w) + ps.tau_held_B_Nm + tau_wave_B;
  if constexpr (kHydrostatics) {
    const Vec3 down_B = down_axis_B(qw, qv);
    force += (ps.weight_N - pc.hydrostatics.buoyancy_N) * down_B;
    torque += pc.hydrostatics.r_B_m.cross(-pc.hydrostatics.buoyancy_N * down_B);
  }
  if (contacts && contacts->count > 0) add_contact_wrench(s, *contacts, cp, force, torque);

  const Vec3& I = veh.inertia_kgm2;
  const double M = veh.mass_kg;
  Packed d;
  d.segment<3>(0) = rotate_unnormalised(qw, qv, v);
  if constexpr (kAddedMass) {
    // PLANT.md 2: (M + A_1) dv/dt = -M w x v - w x (A_1 v_r) - A_1 (w x R^T v_c) + F,
    //             (I + A_2) dw/dt = -w x (I w) - w x (A_2 w) - v_r x (A_1 v_r) + T.
    const Vec3& A1 = pc.added_mass.A1_kg;
    const Vec3& A2 = pc.added_mass.A2_kgm2;
    d.segment<3>(3) = (force - M * w.cross(v) - w.cross(A1.cwiseProduct(v_r)) -
                       A1.cwiseProduct(w.cross(vc_B)))
                          .cwiseProduct(inv_mass);
    d.segment<3>(10) = (torque - w.cross(I.cwiseProduct(w)) - w.cross(A2.cwiseProduct(w)) -
                        munk_term_B(A1, v_r))
                           .cwiseProduct(inv_inertia);
  } else {
    d.segment<3>(3) = force * (1.0 / M) - w.cross(v);
    d.segment<3>(10) = (torque - w.cross(I.cwiseProduct(w))).cwiseProduct(inv_I);
  }
  d[6] = -0.5 * qv.dot(w);
  d.segment<3>(7) = 0.5 * (qw * w + qv.cross(w));
  return d;
}

}  // namespace

PlantStep make_plant_step(const VehicleConfig& veh, const PlantConfig* p) {
  PlantStep ps;
  if (!p || !p->physics_on()) return ps;
  ps.plant = p;
  ps.weight_N = weight_of(veh);
  return ps;
}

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

namespace {
template <bool kCurrent, bool kHydrostatics, bool kAddedMass>
RigidBodyState rk4_step_plant(const VehicleConfig& veh, const RigidBodyState& x,
                              const BodyWrench& actuator, const ContactSet* contacts,
                              const ContactConfig& cp, double h, const PlantStep& ps) {
  const Vec3 inv_I = veh.inertia_kgm2.cwiseInverse();
  const Packed s0 = pack(x);
  {
    // The wave at the three distinct stage times t_k, t_k + h/2, t_k + h (PLANT.md 4).
    Vec3 wave[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    if (!ps.plant->disturbance.wave.empty()) {
      for (int i = 0; i < 3; ++i)
        wave[i] = wave_torque_B_Nm(ps.plant->disturbance.wave, ps.t0_s + 0.5 * h * i);
    }
    // 1 / (M + A_1) and 1 / (I + A_2) once per step rather than a division per stage.
    Vec3 inv_m = Vec3::Zero(), inv_j = inv_I;
    if constexpr (kAddedMass) {
      inv_m = (ps.plant->added_mass.A1_kg + Vec3::Constant(veh.mass_kg)).cwiseInverse();
      inv_j = (veh.inertia_kgm2 + ps.plant->added_mass.A2_kgm2).cwiseInverse();
    }
    auto f = [&](const Packed& s, const Vec3& wave_B) {
      return derivative_plant<kCurrent, kHydrostatics, kAddedMass>(veh, inv_I, s, actuator, contacts, cp, ps, wave_B, inv_m, inv_j);
    };
    const Packed k1 = f(s0, wave[0]);
    const Packed k2 = f(s0 + 0.5 * h * k1, wave[1]);
    const Packed k3 = f(s0 + 0.5 * h * k2, wave[1]);
    const Packed k4 = f(s0 + h * k3, wave[2]);
    RigidBodyState out = unpack(s0 + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
    out.q_NB.normalize();
    return out;
  }
}
}  // namespace

RigidBodyState rk4_step(const VehicleConfig& veh, const RigidBodyState& x,
                        const BodyWrench& actuator, const ContactSet* contacts,
                        const ContactConfig& cp, double h, const PlantStep& ps) {
  using Step = RigidBodyState (*)(const VehicleConfig&, const RigidBodyState&, const BodyWrench&,
                                  const ContactSet*, const ContactConfig&, double,
                                  const PlantStep&);
  // Indexed by current + 2 hydrostatics + 4 added mass.
  static constexpr Step kSteps[8] = {
      rk4_step_plant<false, false, false>, rk4_step_plant<true, false, false>,
      rk4_step_plant<false, true, false>,  rk4_step_plant<true, true, false>,
      rk4_step_plant<false, false, true>,  rk4_step_plant<true, false, true>,
      rk4_step_plant<false, true, true>,   rk4_step_plant<true, true, true>};
  const PlantConfig& pc = *ps.plant;
  const int k = (pc.current.enabled ? 1 : 0) + (pc.hydrostatics.enabled ? 2 : 0) +
                (pc.added_mass.enabled ? 4 : 0);
  return kSteps[k](veh, x, actuator, contacts, cp, h, ps);
}

RigidBodyState rk4_step(const VehicleConfig& veh, const RigidBodyState& x,
                        const BodyWrench& actuator, const ContactSet* contacts,
                        const ContactConfig& cp, double h) {
  PaperStepConstants k;
  k.inv_mass = 1.0 / veh.mass_kg;
  for (int i = 0; i < 3; ++i) k.inv_I[i] = 1.0 / veh.inertia_kgm2[i];
  // [p_N(3), v_B(3), q(w, x, y, z)(4), w_B(3)] as in `Packed`; the stage sums are element-wise,
  // in the order of s0 + (h / 2) k1 and s0 + (h / 6) (k1 + 2 k2 + 2 k3 + k4).
  double s0[13], s[13], k1[13], k2[13], k3[13], k4[13];
  Eigen::Map<Packed>{s0} = pack(x);
  const double half_h = 0.5 * h, sixth_h = h / 6.0;
  paper_derivative(veh, k, s0, actuator, contacts, cp, k1);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + half_h * k1[i];
  paper_derivative(veh, k, s, actuator, contacts, cp, k2);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + half_h * k2[i];
  paper_derivative(veh, k, s, actuator, contacts, cp, k3);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + h * k3[i];
  paper_derivative(veh, k, s, actuator, contacts, cp, k4);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + sixth_h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  RigidBodyState out = unpack(Eigen::Map<const Packed>(s));
  out.q_NB.normalize();
  return out;
}

double kinetic_energy_J(const VehicleConfig& veh, const RigidBodyState& x) {
  return 0.5 * veh.mass_kg * x.v_B_mps.squaredNorm() +
         0.5 * x.w_B_radps.dot(veh.inertia_kgm2.cwiseProduct(x.w_B_radps));
}

}  // namespace auvtune::engine
