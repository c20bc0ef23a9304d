#include "batch_json.hpp"

#include "http/responses.hpp"

namespace auvtune::server {

// Serialises a batch's columns, keeping every n-th sample (n = the client's decimation). The
// column names and units are those of sample_json and the CSV.
std::shared_ptr<const std::string> batch_text(const StateBatch& b, int n) {
  constexpr double deg = 180.0 / 3.14159265358979323846;
  using Sample = engine::ControlSample;
  static const std::vector<std::pair<const char*, double (*)(const Sample&)>> columns = {
      {"t", [](const Sample& s) { return s.t_s; }},
      {"x", [](const Sample& s) { return s.x.p_N_m.x(); }},
      {"y", [](const Sample& s) { return s.x.p_N_m.y(); }},
      {"z", [](const Sample& s) { return s.x.p_N_m.z(); }},
      {"u", [](const Sample& s) { return s.x.v_B_mps.x(); }},
      {"v", [](const Sample& s) { return s.x.v_B_mps.y(); }},
      {"w", [](const Sample& s) { return s.x.v_B_mps.z(); }},
      {"phi", [](const Sample& s) { return s.euler_rad.x() * deg; }},
      {"theta", [](const Sample& s) { return s.euler_rad.y() * deg; }},
      {"psi", [](const Sample& s) { return s.euler_rad.z() * deg; }},
      {"p", [](const Sample& s) { return s.x.w_B_radps.x(); }},
      {"q", [](const Sample& s) { return s.x.w_B_radps.y(); }},
      {"r", [](const Sample& s) { return s.x.w_B_radps.z(); }},
      {"tau_x", [](const Sample& s) { return s.tau_B_Nm.x(); }},
      {"tau_y", [](const Sample& s) { return s.tau_B_Nm.y(); }},
      {"tau_z", [](const Sample& s) { return s.tau_B_Nm.z(); }},
      {"phi_d", [](const Sample& s) { return s.euler_d_rad.x() * deg; }},
      {"theta_d", [](const Sample& s) { return s.euler_d_rad.y() * deg; }},
      {"psi_d", [](const Sample& s) { return s.euler_d_rad.z() * deg; }},
      {"err_deg", [](const Sample& s) { return s.err_rad * deg; }},
      {"qw", [](const Sample& s) { return s.x.q_NB.w(); }},
      {"qx", [](const Sample& s) { return s.x.q_NB.x(); }},
      {"qy", [](const Sample& s) { return s.x.q_NB.y(); }},
      {"qz", [](const Sample& s) { return s.x.q_NB.z(); }},
  };
  // Keep a sample by its place on the run's own time grid, not in the batch, so a client's
  // rate holds across batch boundaries.
  std::vector<size_t> keep;
  for (size_t i = 0; i < b.samples.size(); ++i)
    if ((b.samples[i].step / b.stride_steps) % n == 0) keep.push_back(i);
  Json j;
  j["type"] = "state";
  j["seq"] = b.seq;
  for (const auto& [name, get] : columns) {
    Json col = Json::array();
    for (size_t i : keep) col.push_back(get(b.samples[i]));
    j[name] = std::move(col);
  }
  Json contact = Json::array();
  for (size_t i : keep) contact.push_back(b.samples[i].contact ? 1 : 0);
  j["contact"] = std::move(contact);
  j["stride_s"] = b.stride_s * n;
  if (b.adaptive) {
    Json theta_hat = Json::array();
    for (size_t i : keep) {
      Json th = Json::array();
      for (int k = 0; k < 6; ++k) th.push_back(b.theta_hat[i][k]);
      theta_hat.push_back(std::move(th));
    }
    j["theta_hat"] = std::move(theta_hat);
  }
  j["segment"] = b.segment;
  j["metrics"] = b.metrics;
  return std::make_shared<const std::string>(dump(j));
}

}  // namespace auvtune::server
