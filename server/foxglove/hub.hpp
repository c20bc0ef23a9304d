// The Foxglove endpoint's fan-out (PROTOCOL.md "Foxglove WebSocket"): the live batches and
// events turned into the channels of io/foxglove/channels.hpp once for all clients (the same
// encoders and schemas as the MCAP recordings), at each channel's rate in simulated time, then
// handed to every subscribed client; the session id, new after every reset; the latched /scene;
// and the parameters, pushed to their subscribers whenever anyone changes them. I/O thread only.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "foxglove/protocol.hpp"
#include "http/beast.hpp"
#include "io/foxglove/channels.hpp"
#include "live_sim.hpp"

namespace auvtune::server::foxglove {

class Session;

class Hub {
 public:
  // rates: the per-sample channels' rates in Hz of simulated time (kDefaultRate_hz otherwise).
  // config: the live config now (LiveSim::config_json() without "live").
  Hub(asio::io_context& ioc, LiveSim& live, std::map<Channel, double> rates,
      std::function<engine::Config()> config);
  ~Hub();

  void add(const std::shared_ptr<Session>& s);
  void remove(const std::shared_ptr<Session>& s);
  std::size_t clients() const { return sessions_.size(); }
  const std::string& session_id() const { return session_id_; }
  std::uint64_t time_ns() const { return time_ns_; }
  double rate_hz(Channel c) const;

  // What a client gets when it connects: serverInfo, advertise, advertiseServices, the time.
  void greet(Session& s);
  // A client subscribed to c: /scene is latched (the latest scene goes to it at once).
  void subscribed(Session& s, Channel c);
  // The parameters now: live_parameter_values of the live config snapshot.
  Json parameters() const;

  void on_batch(const StateBatch& b);
  void on_event(const Json& event);

  // The fan-out's cost on the I/O thread (GET /api/health "foxglove").
  double fanout_us_max() const { return fanout_us_max_; }
  double fanout_us_mean() const { return batches_ ? fanout_us_sum_ / batches_ : 0.0; }

 private:
  void reconfigure(bool scene);
  void refresh_parameters();
  void push_parameter_changes();
  void broadcast(Channel c, std::uint64_t t_ns, const std::shared_ptr<const std::string>& payload);
  static std::string new_session_id();

  asio::io_context& ioc_;
  LiveSim& live_;
  std::function<engine::Config()> config_;
  std::array<std::uint64_t, io::foxglove::kChannelCount> period_ns_{};
  std::array<std::uint64_t, io::foxglove::kChannelCount> next_due_ns_{};
  std::set<std::shared_ptr<Session>> sessions_;
  std::unique_ptr<io::foxglove::SampleEncoder> encoder_;
  std::shared_ptr<const std::string> scene_;
  std::string mesh_obj_;
  std::string session_id_;
  std::uint64_t time_ns_ = 0;
  const void* columns_ = nullptr;
  double last_t_s_ = -1.0;
  int segment_ = -1;
  Json metrics_;
  bool adaptive_ = false;
  bool scene_pending_ = false;  // a reset: the new run's encoder and /scene after the barrier
  // With no client connected nothing is rebuilt or read back (a looping scenario at full speed
  // resets every few tens of ms, and each rebuild encodes the mesh): the first client to
  // connect finds this set and the hub catches up then.
  bool stale_ = false;
  std::map<std::string, Json> last_parameters_;  // name -> {"name", "value", "type"?}
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);  // for read_loop's callback
  double fanout_us_max_ = 0.0, fanout_us_sum_ = 0.0;
  long batches_ = 0;
};

}  // namespace auvtune::server::foxglove
