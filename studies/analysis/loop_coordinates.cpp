#include "loop_coordinates.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace auvtune::studies::analysis {
namespace {

constexpr int kBody = 9;  // v_B, delta, w_B
const char* const kAxis[3] = {"roll", "pitch", "yaw"};
const char* const kTranslation[3] = {"surge", "sway", "heave"};
const char* const kTheta[7] = {"I_xx", "a_p", "I_yy", "a_q", "I_zz", "a_r", "z_b B"};

// The rotation vector of q_op^* (x) q, body axes of the operating attitude.
Vec3 rotation_between(const Quat& q_op, const Quat& q) {
  return engine::so3_log((q_op.conjugate() * q).toRotationMatrix());
}

void add_body_labels(std::vector<StateLabel>& out, int delay) {
  const std::string prefix = delay ? "delayed " + std::to_string(delay) + ": " : "";
  for (int i = 0; i < 3; ++i)
    out.push_back({prefix + kTranslation[i] + " velocity", kTranslation[i], StateKind::kVelocity, "m/s", delay});
  for (int i = 0; i < 3; ++i)
    out.push_back({prefix + kAxis[i] + " angle", kAxis[i], StateKind::kAngle, "rad", delay});
  for (int i = 0; i < 3; ++i)
    out.push_back({prefix + kAxis[i] + " rate", kAxis[i], StateKind::kRate, "rad/s", delay});
}

void write_body(const RigidBodyState& s, const RigidBodyState& op, Eigen::Ref<Eigen::VectorXd> z) {
  z.segment<3>(0) = s.v_B_mps - op.v_B_mps;
  z.segment<3>(3) = rotation_between(op.q_NB, s.q_NB);
  z.segment<3>(6) = s.w_B_radps - op.w_B_radps;
}

RigidBodyState read_body(const RigidBodyState& op, const Eigen::Ref<const Eigen::VectorXd>& z) {
  RigidBodyState s = op;
  s.v_B_mps = op.v_B_mps + z.segment<3>(0);
  s.q_NB = (op.q_NB * engine::quat_exp(z.segment<3>(3))).normalized();
  s.w_B_radps = op.w_B_radps + z.segment<3>(6);
  return s;
}

}  // namespace

std::vector<bool> controller_coordinates(ControllerKind kind, bool estimates_live, bool restoring_term) {
  if (kind == ControllerKind::kPid) return {true, true, true};
  std::vector<bool> on(7, estimates_live);
  on[6] = estimates_live && restoring_term;
  return on;
}

LoopCoordinates::LoopCoordinates(const LoopState& op, ControllerKind kind,
                                 const std::vector<bool>& controller_states)
    : op_(op) {
  if (static_cast<Eigen::Index>(controller_states.size()) != op.controller.size())
    throw std::invalid_argument("controller_states has " + std::to_string(controller_states.size()) +
                                " entries; the controller has " + std::to_string(op.controller.size()) +
                                " states");
  add_body_labels(labels_, 0);
  for (int i = 0; i < static_cast<int>(controller_states.size()); ++i) {
    if (!controller_states[i]) continue;
    controller_index_.push_back(i);
    if (kind == ControllerKind::kPid)
      labels_.push_back({std::string(kAxis[i]) + " integrator", kAxis[i], StateKind::kIntegrator, "rad s", 0});
    else
      labels_.push_back({std::string("Theta-hat ") + kTheta[i], i < 6 ? kAxis[i / 2] : "pitch",
                         StateKind::kEstimate, i % 2 == 0 && i < 6 ? "kg m^2" : (i < 6 ? "N m s^2" : "N m"), 0});
  }
  for (Eigen::Index k = 0; k < op.thrust_N.size(); ++k)
    labels_.push_back({"thruster " + std::to_string(k + 1) + " thrust", "thrusters", StateKind::kThrust, "N", 0});
  for (size_t d = 0; d < op.delay_line.size(); ++d)
    add_body_labels(labels_, static_cast<int>(op.delay_line.size() - d));  // oldest: the largest delay
}

LoopState LoopCoordinates::at(const Eigen::VectorXd& z) const {
  if (z.size() != size()) throw std::invalid_argument("z has the wrong size");
  LoopState s = op_;
  s.x = read_body(op_.x, z.segment(0, kBody));
  int k = kBody;
  for (int i : controller_index_) s.controller[i] = op_.controller[i] + z[k++];
  for (Eigen::Index i = 0; i < op_.thrust_N.size(); ++i) s.thrust_N[i] = op_.thrust_N[i] + z[k++];
  for (size_t d = 0; d < op_.delay_line.size(); ++d, k += kBody)
    s.delay_line[d] = read_body(op_.delay_line[d], z.segment(k, kBody));
  return s;
}

Eigen::VectorXd LoopCoordinates::of(const LoopState& s) const {
  Eigen::VectorXd z(size());
  write_body(s.x, op_.x, z.segment(0, kBody));
  int k = kBody;
  for (int i : controller_index_) z[k++] = s.controller[i] - op_.controller[i];
  for (Eigen::Index i = 0; i < op_.thrust_N.size(); ++i) z[k++] = s.thrust_N[i] - op_.thrust_N[i];
  for (size_t d = 0; d < op_.delay_line.size(); ++d, k += kBody)
    write_body(s.delay_line[d], op_.delay_line[d], z.segment(k, kBody));
  return z;
}

Eigen::VectorXd LoopCoordinates::steps() const {
  // 1e-6 of the coordinate's scale. The damping a |w| w of Table 3 is only once differentiable
  // at w = 0, where a central difference gives a h instead of 0 (1e-9 of the rate's entry here);
  // the rounding error, 1e-16 of the state over h, stays near 1e-10.
  Eigen::VectorXd h = Eigen::VectorXd::Constant(size(), 1e-6);
  int k = kBody;
  for (int i : controller_index_) h[k++] = 1e-6 * std::max(1.0, std::abs(op_.controller[i]));
  for (Eigen::Index i = 0; i < op_.thrust_N.size(); ++i) h[k++] = 1e-6 * std::max(1.0, std::abs(op_.thrust_N[i]));
  return h;
}

}  // namespace auvtune::studies::analysis
