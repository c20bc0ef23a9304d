#include "batch_json.hpp"

#include "http/responses.hpp"
#include "io/sample_columns.hpp"

namespace auvtune::server {

// The batch's columns are the in_batch ones of io/sample_columns.hpp, whose names and units the
// CSV and sample_json share.
std::shared_ptr<const std::string> batch_text(const StateBatch& b, int n) {
  // Keep a sample by its place on the run's own time grid, not in the batch, so a client's
  // rate holds across batch boundaries.
  std::vector<size_t> keep;
  for (size_t i = 0; i < b.samples.size(); ++i)
    if ((b.samples[i].step / b.stride_steps) % n == 0) keep.push_back(i);
  Json j;
  j["type"] = "state";
  j["seq"] = b.seq;
  for (const auto& c : b.columns ? *b.columns : io::sample_columns()) {
    if (!c.in_batch) continue;
    Json col = Json::array();
    for (size_t i : keep) {
      const double v = c.read(b.samples[i]);
      col.push_back(c.integer ? Json(static_cast<long>(v)) : Json(v));
    }
    j[c.name] = std::move(col);
  }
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

Json batch_columns_json(const std::vector<io::SampleColumn>& columns) {
  Json cols = Json::array();
  for (const auto& c : columns)
    if (c.in_batch) cols.push_back({{"name", c.name}, {"unit", c.unit}});
  return cols;
}

}  // namespace auvtune::server
