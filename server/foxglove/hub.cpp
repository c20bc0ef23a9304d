#include "foxglove/hub.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "foxglove/session.hpp"
#include "http/security.hpp"
#include "io/mcap_recording.hpp"
#include "live_parameters.hpp"

namespace auvtune::server::foxglove {
namespace fg = io::foxglove;
namespace {

constexpr std::array<Channel, 5> kRated = {Channel::kState, Channel::kSetpoint, Channel::kTf,
                                           Channel::kThetaHat, Channel::kThrusters};
// Faster than real time a batch may hold many periods of simulated time; each rated channel
// sends at most this many times its rate per wall-clock second (the batches come every
// LiveSim::kBatchPeriod_s), as the own stream thins out past LiveSim::kMaxStreamFactor.
constexpr double kMaxWallFactor = LiveSim::kMaxStreamFactor;

int index(Channel c) { return static_cast<int>(c); }

}  // namespace

Hub::Hub(asio::io_context& ioc, LiveSim& live, std::map<Channel, double> rates,
         std::function<engine::Config()> config)
    : ioc_(ioc),
      live_(live),
      config_(std::move(config)),
      mesh_obj_(io::default_vehicle_mesh()),
      session_id_(new_session_id()) {
  for (Channel c : kRated) {
    const auto it = rates.find(c);
    const double hz = it == rates.end() ? kDefaultRate_hz : it->second;
    period_ns_[index(c)] = static_cast<std::uint64_t>(std::llround(1e9 / hz));
  }
  reconfigure(false);
  for (const Json& p : live_parameter_values(live_.config_json(), live_.status().t_s))
    last_parameters_[p["name"]] = p;
}

Hub::~Hub() { *alive_ = false; }

double Hub::rate_hz(Channel c) const {
  return period_ns_[index(c)] ? 1e9 / static_cast<double>(period_ns_[index(c)]) : 0.0;
}

std::string Hub::new_session_id() { return "auvtune-" + random_hex(8); }

void Hub::add(const std::shared_ptr<Session>& s) {
  if (sessions_.empty() && stale_) {
    stale_ = false;
    scene_pending_ = false;
    reconfigure(false);
    for (const Json& p : parameters()) last_parameters_[p["name"]] = p;
  }
  sessions_.insert(s);
}
void Hub::remove(const std::shared_ptr<Session>& s) { sessions_.erase(s); }

void Hub::greet(Session& s) {
  s.send_json(server_info(session_id_));
  s.send_json(advertise());
  s.send_json(advertise_services());
  s.send_time(std::make_shared<const std::string>(time_frame(time_ns_)));
}

void Hub::subscribed(Session& s, Channel c) {
  if (c == Channel::kScene && scene_) s.send_data(c, time_ns_, scene_);
}

Json Hub::parameters() const {
  return live_parameter_values(live_.config_json(), live_.status().t_s);
}

void Hub::reconfigure(bool scene) {
  engine::Config cfg;
  try {
    cfg = config_();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "auvtune: foxglove: cannot read the live config: %s\n", e.what());
    return;
  }
  if (encoder_) {
    encoder_->reconfigure(cfg);
  } else {
    encoder_ = std::make_unique<fg::SampleEncoder>(cfg);
  }
  adaptive_ = cfg.controller == engine::ControllerKind::kAdaptive;
  encoder_->set_adaptive(adaptive_);
  scene_ = std::make_shared<const std::string>(
      fg::scene_update_message(cfg, mesh_obj_, last_t_s_ < 0 ? 0.0 : last_t_s_));
  if (scene) broadcast(Channel::kScene, time_ns_, scene_);
}

void Hub::broadcast(Channel c, std::uint64_t t_ns,
                    const std::shared_ptr<const std::string>& payload) {
  for (const auto& s : sessions_) s->send_data(c, t_ns, payload);
}

void Hub::on_batch(const StateBatch& b) {
  if (b.samples.empty()) return;
  const auto t0 = std::chrono::steady_clock::now();
  // The simulation went back in time (a reset, a looped scenario): every channel starts again.
  const bool reset = last_t_s_ >= 0.0 && b.samples.front().t_s < last_t_s_;
  if (reset) next_due_ns_.fill(0);
  // The plant changed (PUT /api/plant): its parts' fields come and go in /auv/state.
  if (columns_ != nullptr && b.columns.get() != columns_) {
    if (sessions_.empty()) stale_ = true;
    else reconfigure(false);
  }
  columns_ = b.columns.get();
  if (b.adaptive != adaptive_) {
    adaptive_ = b.adaptive;
    encoder_->set_adaptive(adaptive_);
  }
  // A segment ended: its live metrics as the last batch had them (as the live recordings do).
  if (segment_ >= 0 && b.segment != segment_ && metrics_.is_object()) {
    Json m = metrics_;
    m["controller"] = adaptive_ ? "adaptive" : "pid";
    broadcast(Channel::kMetrics, time_ns_, std::make_shared<const std::string>(m.dump()));
  }
  segment_ = b.segment;
  metrics_ = b.metrics;

  std::array<bool, fg::kChannelCount> wanted{};
  bool any = false;
  for (const auto& s : sessions_)
    for (Channel c : kRated)
      if (s->subscription(c)) wanted[index(c)] = any = true;
  // Each channel's most messages in one batch (about kBatchPeriod_s of wall time).
  auto cap = [&](int k) {
    return std::max<long>(1, std::lround(kMaxWallFactor * LiveSim::kBatchPeriod_s * 1e9 /
                                         static_cast<double>(period_ns_[k])));
  };
  std::array<long, fg::kChannelCount> sent{};
  engine::ControllerTelemetry tel;
  tel.restoring_hat_Nm = std::numeric_limits<double>::quiet_NaN();  // not streamed
  for (std::size_t i = 0; i < b.samples.size(); ++i) {
    const engine::ControlSample& smp = b.samples[i];
    const std::uint64_t t_ns = fg::time_ns(smp.t_s);
    std::array<bool, fg::kChannelCount> due{};
    bool any_due = false;
    for (Channel c : kRated) {
      const int k = index(c);
      if (t_ns < next_due_ns_[k]) continue;
      next_due_ns_[k] = (t_ns / period_ns_[k] + 1) * period_ns_[k];
      if (wanted[k] && sent[k] < cap(k)) due[k] = any_due = true;
    }
    if (!any || !any_due) continue;
    tel.theta_hat = i < b.theta_hat.size() ? b.theta_hat[i] : engine::Vec6::Zero().eval();
    encoder_->encode(smp, tel);
    auto out = [&](Channel c, std::string_view text) {
      if (!due[index(c)] || text.empty()) return;
      ++sent[index(c)];
      broadcast(c, t_ns, std::make_shared<const std::string>(text));
    };
    out(Channel::kState, encoder_->state());
    out(Channel::kSetpoint, encoder_->setpoint());
    out(Channel::kTf, encoder_->tf_body());
    if (due[index(Channel::kTf)])
      broadcast(Channel::kTf, t_ns, std::make_shared<const std::string>(encoder_->tf_desired()));
    out(Channel::kThetaHat, encoder_->theta_hat());
    out(Channel::kThrusters, encoder_->thrusters());
  }
  last_t_s_ = b.samples.back().t_s;
  time_ns_ = fg::time_ns(last_t_s_);
  // After the batch's messages: the clients' clock is the simulation's.
  const auto frame = std::make_shared<const std::string>(time_frame(time_ns_));
  for (const auto& s : sessions_) s->send_time(frame);
  if (any) {
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    fanout_us_max_ = std::max(fanout_us_max_, us);
    fanout_us_sum_ += us;
    ++batches_;
  }
}

void Hub::on_event(const Json& event) {
  const std::string name = event.value("event", "");
  // Experiment, sweep and tune events are not the live run's.
  if (name.empty() || name == "experiment" || name == "sweep" || name == "tune") return;
  if (name == "reset") {
    // A new run: clients clear what they hold when the session id changes.
    session_id_ = new_session_id();
    next_due_ns_.fill(0);
    scene_pending_ = true;  // another scenario may have another tank: /scene again
    const double t = event.value("t", 0.0);
    time_ns_ = fg::time_ns(t);
    for (const auto& s : sessions_) {
      s->send_json(server_info(session_id_));
      s->send_time(std::make_shared<const std::string>(time_frame(time_ns_)));
    }
  }
  if (sessions_.empty()) {
    // Nobody to tell: the parameters and the scene are read again when someone connects.
    if (name != "contact_begin" && name != "contact_end") stale_ = true;
    return;
  }
  const int level = name == "fault"           ? static_cast<int>(fg::LogLevel::kError)
                    : name == "contact_begin" ? static_cast<int>(fg::LogLevel::kWarning)
                                              : static_cast<int>(fg::LogLevel::kInfo);
  Json rest = event;
  rest.erase("type");
  rest.erase("event");
  rest.erase("t");
  std::string text = name;
  if (!rest.empty()) text += " " + rest.dump(-1, ' ', false, Json::error_handler_t::replace);
  const double t = event.value("t", last_t_s_ < 0 ? 0.0 : last_t_s_);
  broadcast(Channel::kEvents, fg::time_ns(t),
            std::make_shared<const std::string>(
                fg::log_message(t, static_cast<fg::LogLevel>(level), text)));
  if (name == "gains" || name == "controller" || name == "setpoint" || name == "schedule" ||
      name == "reset" || name == "segment" || name == "end")
    refresh_parameters();
}

// The event is sent from inside the command, before LiveSim updates its config snapshot: a read
// of the loop is served only after that command, so its answer is a barrier after which the
// snapshot has the change.
void Hub::refresh_parameters() {
  std::weak_ptr<bool> alive = alive_;
  live_.read_loop([this, alive, &ioc = ioc_](LoopSnapshot) {
    asio::post(ioc, [this, alive] {
      if (auto a = alive.lock(); a && *a) push_parameter_changes();
    });
  });
}

void Hub::push_parameter_changes() {
  Json changed = Json::array();
  for (Json& p : parameters()) {
    const std::string name = p["name"];
    auto it = last_parameters_.find(name);
    if (it != last_parameters_.end() && it->second == p) continue;
    last_parameters_[name] = p;
    changed.push_back(std::move(p));
  }
  if (scene_pending_) {
    scene_pending_ = false;
    reconfigure(true);
  }
  if (changed.empty()) return;
  for (const auto& s : sessions_) {
    Json mine = Json::array();
    for (const Json& p : changed)
      if (s->subscribed_to_parameter(p["name"])) mine.push_back(p);
    if (!mine.empty()) s->send_json(parameter_values(std::move(mine), std::nullopt));
  }
}

}  // namespace auvtune::server::foxglove
