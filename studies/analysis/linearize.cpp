#include "linearize.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace auvtune::studies::analysis {

LoopMap::LoopMap(Simulation& sim, const LoopCoordinates& coords)
    : sim_(sim), coords_(coords), ratio_(sim.config().control_ratio()) {
  if (coords.op().step % ratio_ != 0)
    throw std::invalid_argument("the operating point is not at a control sample");
}

Eigen::VectorXd LoopMap::advance(const Eigen::VectorXd& z, const Vec3& d_B_Nm, Vec3* y_B_Nm) const {
  sim_.set_loop_state(coords_.at(z));
  sim_.set_torque_injection_B_Nm(d_B_Nm);
  for (int i = 0; i < ratio_; ++i) {
    sim_.step();
    if (i == 0 && y_B_Nm) *y_B_Nm = sim_.torque_command_B_Nm();
    if (sim_.fault()) throw std::runtime_error("the step failed near the operating point: " + *sim_.fault());
  }
  sim_.set_torque_injection_B_Nm(Vec3::Zero());
  return coords_.of(sim_.loop_state());
}

LinearLoop linearize(const LoopMap& map, double T_c_s) {
  const LoopCoordinates& c = map.coordinates();
  const int n = c.size();
  LinearLoop l;
  l.T_c_s = T_c_s;
  l.labels = c.labels();
  l.A.resize(n, n);
  l.B.resize(n, 3);
  l.C.resize(3, n);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  l.drift = map.advance(zero, Vec3::Zero(), &l.command_B_Nm);
  const Eigen::VectorXd h = c.steps();
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd dz = zero;
    dz[j] = h[j];
    Vec3 y_plus, y_minus;
    const Eigen::VectorXd f_plus = map.advance(dz, Vec3::Zero(), &y_plus);
    const Eigen::VectorXd f_minus = map.advance(-dz, Vec3::Zero(), &y_minus);
    l.A.col(j) = (f_plus - f_minus) / (2.0 * h[j]);
    l.C.col(j) = (y_plus - y_minus) / (2.0 * h[j]);
  }
  // d enters the actuators linearly until they clip: a step of 1e-4 N m (1e-6 of the box).
  constexpr double kTorqueStep_Nm = 1e-4;
  for (int i = 0; i < 3; ++i) {
    const Vec3 d = kTorqueStep_Nm * Vec3::Unit(i);
    l.B.col(i) = (map.advance(zero, d) - map.advance(zero, -d)) / (2.0 * kTorqueStep_Nm);
  }
  return l;
}

std::vector<Pole> closed_loop_poles(const LinearLoop& l) {
  const Eigen::Index n = l.A.rows();
  Eigen::EigenSolver<Eigen::MatrixXd> eig(l.A, true);
  if (eig.info() != Eigen::Success) throw std::runtime_error("the eigenvalues of the linearised loop did not converge");
  const Eigen::MatrixXcd V = eig.eigenvectors();
  // Left eigenvectors are the rows of V^-1 (V is invertible unless A is defective; then the
  // participation factors are only indicative, and the pseudo-inverse keeps them finite).
  Eigen::FullPivLU<Eigen::MatrixXcd> lu(V);
  const Eigen::MatrixXcd W = lu.isInvertible() ? Eigen::MatrixXcd(lu.inverse())
                                               : Eigen::MatrixXcd(V.completeOrthogonalDecomposition().pseudoInverse());
  std::vector<Pole> out;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> z = eig.eigenvalues()[i];
    if (z.imag() < -1e-12 * std::max(1.0, std::abs(z))) continue;  // listed with its upper twin
    Pole p;
    p.z = z.imag() < 0.0 ? std::conj(z) : z;
    p.pair = std::abs(z.imag()) > 1e-12 * std::max(1.0, std::abs(z));
    if (!p.pair) p.z = {z.real(), 0.0};
    if (std::abs(z) > 1e-12) {
      const std::complex<double> s = std::log(p.z) / l.T_c_s;
      p.s = s;
      p.wn_radps = std::abs(s);
      p.zeta = p.wn_radps > 0.0 ? -s.real() / p.wn_radps : 1.0;
      if (s.real() < 0.0) p.tau_s = -1.0 / s.real();
    }
    std::vector<double> share(static_cast<size_t>(n));
    double total = 0.0;
    for (Eigen::Index k = 0; k < n; ++k) total += share[k] = std::abs(V(k, i) * W(i, k));
    std::map<std::string, double> by_group;
    Eigen::Index best = 0;
    for (Eigen::Index k = 0; k < n; ++k) {
      if (share[k] > share[best]) best = k;
      by_group[l.labels[k].group] += share[k];
    }
    p.dominant = l.labels[best].name;
    p.participation = total > 0.0 ? share[best] / total : 0.0;
    p.group = std::max_element(by_group.begin(), by_group.end(),
                               [](const auto& a, const auto& b) { return a.second < b.second; })->first;
    out.push_back(p);
  }
  std::sort(out.begin(), out.end(), [](const Pole& a, const Pole& b) {
    if (a.s.has_value() != b.s.has_value()) return a.s.has_value();
    return a.wn_radps < b.wn_radps;
  });
  return out;
}

}  // namespace auvtune::studies::analysis
