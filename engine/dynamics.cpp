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
// disturbance torque and added mass, on the packed layout one component at a time as
// paper_derivative is (Eigen's three-vector expressions cost twice the instructions: issue 12's
// BM_PoolRealistic). Kept apart from paper_derivative so that a run with these parts off computes
// exactly what it did before they existed. The parts that are on are template arguments:
// rk4_step picks the instance once per step, so a stage neither tests the config nor pays for a
// part that is off.
struct PlantStepConstants {
  double inv_m[3];          // 1 / (M + A_1) per axis (1 / M without added mass)
  double inv_j[3];          // 1 / (I + A_2) per axis (1 / I without added mass)
  double j[3];              // I + A_2 per axis (I without added mass)
  double mass_kg;           // M
  double net_weight_N;      // W - B
  double buoyancy_N;        // B
  const double* r_B_m;      // centre of buoyancy, body
  const double* A1_kg;      // A_1 diagonal
  const double* v_c_N_mps;  // current, NED, held over the step
  const double* tau_held_B_Nm;
};

template <bool kCurrent, bool kHydrostatics, bool kAddedMass>
__attribute__((optimize("no-tree-slp-vectorize"))) void plant_derivative(
    const VehicleConfig& veh, const PlantStepConstants& k, const double* s,
    const BodyWrench& actuator, const ContactSet* contacts, const ContactConfig& cp,
    const Vec3& tau_wave_B, double* d) {
  const double vx = s[3], vy = s[4], vz = s[5];
  const double qw = s[6], ux = s[7], uy = s[8], uz = s[9];
  const double wx = s[10], wy = s[11], wz = s[12];
  // 1 / |q|^2 once for the rotations below (the stage quaternion is not unit).
  const double inv_n2 = 1.0 / (qw * qw + ((ux * ux + uy * uy) + uz * uz));

  // R^T v_c, the current seen from the body: v_c + 2/|q|^2 (-qw (u x v_c) + u x (u x v_c)).
  double cbx = 0.0, cby = 0.0, cbz = 0.0;
  if constexpr (kCurrent) {
    const double cx = k.v_c_N_mps[0], cy = k.v_c_N_mps[1], cz = k.v_c_N_mps[2];
    const double ax = uy * cz - uz * cy, ay = uz * cx - ux * cz, az = ux * cy - uy * cx;
    const double kq = 2.0 * inv_n2;
    cbx = cx + kq * ((uy * az - uz * ay) - qw * ax);
    cby = cy + kq * ((uz * ax - ux * az) - qw * ay);
    cbz = cz + kq * ((ux * ay - uy * ax) - qw * az);
  }
  const double rx = vx - cbx, ry = vy - cby, rz = vz - cbz;  // v_r

  const Vec3& Dl = veh.drag_linear_Nspm;
  const Vec3& Dq = veh.drag_quadratic_Ns2pm2;
  const Vec3& a = veh.damping_quadratic_Nms2;
  const Vec3& b = veh.damping_linear_Nms;
  double fx = actuator.f_B_N.x() - (Dl.x() * rx + Dq.x() * (std::abs(rx) * rx));
  double fy = actuator.f_B_N.y() - (Dl.y() * ry + Dq.y() * (std::abs(ry) * ry));
  double fz = actuator.f_B_N.z() - (Dl.z() * rz + Dq.z() * (std::abs(rz) * rz));
  double tx = actuator.tau_B_Nm.x() - (a.x() * (std::abs(wx) * wx) + b.x() * wx) +
              (k.tau_held_B_Nm[0] + tau_wave_B.x());
  double ty = actuator.tau_B_Nm.y() - (a.y() * (std::abs(wy) * wy) + b.y() * wy) +
              (k.tau_held_B_Nm[1] + tau_wave_B.y());
  double tz = actuator.tau_B_Nm.z() - (a.z() * (std::abs(wz) * wz) + b.z() * wz) +
              (k.tau_held_B_Nm[2] + tau_wave_B.z());
  if constexpr (kHydrostatics) {
    // R^T e_3 (down in body axes), then f = (W - B) R^T e_3 and r_B x (-B R^T e_3).
    const double ex = inv_n2 * (2.0 * (ux * uz - qw * uy));
    const double ey = inv_n2 * (2.0 * (uy * uz + qw * ux));
    const double ez = inv_n2 * (((qw * qw - ux * ux) - uy * uy) + uz * uz);
    fx += k.net_weight_N * ex;
    fy += k.net_weight_N * ey;
    fz += k.net_weight_N * ez;
    const double bx = -k.buoyancy_N * ex, by = -k.buoyancy_N * ey, bz = -k.buoyancy_N * ez;
    const double* r = k.r_B_m;
    tx += r[1] * bz - r[2] * by;
    ty += r[2] * bx - r[0] * bz;
    tz += r[0] * by - r[1] * bx;
  }
  if (contacts && contacts->count > 0) {
    Vec3 force(fx, fy, fz), torque(tx, ty, tz);
    add_contact_wrench(Eigen::Map<const Packed>(s), *contacts, cp, force, torque);
    fx = force.x(), fy = force.y(), fz = force.z();
    tx = torque.x(), ty = torque.y(), tz = torque.z();
  }
  // dp_N/dt = R v: v + 2/|q|^2 (qw (u x v) + u x (u x v)).
  {
    const double kq = 2.0 * inv_n2;
    const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    d[0] = vx + kq * (qw * cx + (uy * cz - uz * cy));
    d[1] = vy + kq * (qw * cy + (uz * cx - ux * cz));
    d[2] = vz + kq * (qw * cz + (ux * cy - uy * cx));
  }
  const double wvx = wy * vz - wz * vy, wvy = wz * vx - wx * vz, wvz = wx * vy - wy * vx;
  const double hx = k.j[0] * wx, hy = k.j[1] * wy, hz = k.j[2] * wz;  // (I + A_2) w
  const double whx = wy * hz - wz * hy, why = wz * hx - wx * hz, whz = wx * hy - wy * hx;
  if constexpr (kAddedMass) {
    // PLANT.md 2: (M + A_1) dv/dt = -M w x v - w x (A_1 v_r) - A_1 (w x R^T v_c) + F,
    //             (I + A_2) dw/dt = -w x ((I + A_2) w) - v_r x (A_1 v_r) + T.
    const double* A1 = k.A1_kg;
    const double px = A1[0] * rx, py = A1[1] * ry, pz = A1[2] * rz;  // A_1 v_r
    const double wpx = wy * pz - wz * py, wpy = wz * px - wx * pz, wpz = wx * py - wy * px;
    double gx = fx - k.mass_kg * wvx - wpx, gy = fy - k.mass_kg * wvy - wpy,
           gz = fz - k.mass_kg * wvz - wpz;
    if constexpr (kCurrent) {
      gx -= A1[0] * (wy * cbz - wz * cby);
      gy -= A1[1] * (wz * cbx - wx * cbz);
      gz -= A1[2] * (wx * cby - wy * cbx);
    }
    d[3] = gx * k.inv_m[0];
    d[4] = gy * k.inv_m[1];
    d[5] = gz * k.inv_m[2];
    // The Munk moment v_r x (A_1 v_r).
    const double mx = ry * pz - rz * py, my = rz * px - rx * pz, mz = rx * py - ry * px;
    d[10] = (tx - whx - mx) * k.inv_j[0];
    d[11] = (ty - why - my) * k.inv_j[1];
    d[12] = (tz - whz - mz) * k.inv_j[2];
  } else {
    d[3] = fx * k.inv_m[0] - wvx;
    d[4] = fy * k.inv_m[1] - wvy;
    d[5] = fz * k.inv_m[2] - wvz;
    d[10] = (tx - whx) * k.inv_j[0];
    d[11] = (ty - why) * k.inv_j[1];
    d[12] = (tz - whz) * k.inv_j[2];
  }
  d[6] = -0.5 * ((ux * wx + uy * wy) + uz * wz);
  d[7] = 0.5 * (qw * wx + (uy * wz - uz * wy));
  d[8] = 0.5 * (qw * wy + (uz * wx - ux * wz));
  d[9] = 0.5 * (qw * wz + (ux * wy - uy * wx));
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
  const PlantConfig& pc = *ps.plant;
  // The wave at the three distinct stage times t_k, t_k + h/2, t_k + h (PLANT.md 4).
  Vec3 wave[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  if (ps.wave_given) {
    for (int i = 0; i < 3; ++i) wave[i] = ps.tau_wave_B_Nm[i];
  } else if (!pc.disturbance.wave.empty()) {
    for (int i = 0; i < 3; ++i)
      wave[i] = wave_torque_B_Nm(pc.disturbance.wave, ps.t0_s + 0.5 * h * i);
  }
  // What does not change over the step, once: 1 / (M + A_1), 1 / (I + A_2) and the
  // hydrostatic coefficients.
  PlantStepConstants k;
  for (int i = 0; i < 3; ++i) {
    const double m = kAddedMass ? veh.mass_kg + pc.added_mass.A1_kg[i] : veh.mass_kg;
    k.j[i] = kAddedMass ? veh.inertia_kgm2[i] + pc.added_mass.A2_kgm2[i] : veh.inertia_kgm2[i];
    k.inv_m[i] = 1.0 / m;
    k.inv_j[i] = 1.0 / k.j[i];
  }
  k.mass_kg = veh.mass_kg;
  k.net_weight_N = ps.weight_N - pc.hydrostatics.buoyancy_N;
  k.buoyancy_N = pc.hydrostatics.buoyancy_N;
  k.r_B_m = pc.hydrostatics.r_B_m.data();
  k.A1_kg = pc.added_mass.A1_kg.data();
  k.v_c_N_mps = ps.v_c_N_mps.data();
  k.tau_held_B_Nm = ps.tau_held_B_Nm.data();

  const auto f = [&](const double* s, const Vec3& wave_B, double* d) {
    plant_derivative<kCurrent, kHydrostatics, kAddedMass>(veh, k, s, actuator, contacts, cp,
                                                          wave_B, d);
  };
  double s0[13], s[13], k1[13], k2[13], k3[13], k4[13];
  Eigen::Map<Packed>{s0} = pack(x);
  const double half_h = 0.5 * h, sixth_h = h / 6.0;
  f(s0, wave[0], k1);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + half_h * k1[i];
  f(s, wave[1], k2);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + half_h * k2[i];
  f(s, wave[1], k3);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + h * k3[i];
  f(s, wave[2], k4);
  for (int i = 0; i < 13; ++i) s[i] = s0[i] + sixth_h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  RigidBodyState out = unpack(Eigen::Map<const Packed>(s));
  out.q_NB.normalize();
  return out;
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
