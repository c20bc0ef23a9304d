// The HTTP and WebSocket front of the live simulation (Boost.Beast on one I/O thread).
// Requests are checked (Host, Origin, Content-Type, token, size) before any handler runs;
// handlers only post commands to LiveSim and read its snapshots.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "experiment_store.hpp"

namespace auvtune::server {

struct ServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;                // 0 picks a free port (tests)
  std::filesystem::path data_dir = "data";
  std::string scenario = "paper-table4";
  std::vector<std::string> allow_hosts;      // extra Host names accepted
  std::vector<std::string> allow_origins;    // extra Origins accepted, exact scheme://host:port
  double stream_rate_hz = 1000.0;
  // The Foxglove endpoint's per-sample channels (/auv/state, /auv/setpoint, /tf,
  // /auv/theta_hat, /auv/thrusters) by topic: Hz of simulated time, 100 unless given
  // (--foxglove-rate TOPIC=HZ).
  std::map<std::string, double> foxglove_rates_hz;
  int workers = 0;                           // experiment workers; 0 = one per core
  std::filesystem::path web_dir;             // static files (the web build output)
  std::string config_dir;
  // What one client can hold (issue 10). Connections: all of them, from one address, and the
  // last few kept for clients that prove the token (off loopback; on loopback all are trusted).
  size_t max_connections = 256;
  size_t max_connections_per_address = 64;   // --max-connections-per-address
  size_t reserved_auth_connections = 16;     // of max_connections
  // WebSockets that have not authenticated yet: a budget of their own, and a deadline.
  size_t max_unauthenticated_ws = 16;
  double ws_auth_timeout_s = 5.0;
  // A request's header and body must arrive within this (slow clients hold a slot no longer).
  double request_timeout_s = 10.0;
  size_t max_schedule_rows = 1000;           // --max-schedule-rows
  ExperimentLimits experiment_limits;        // --max-steps, --max-rows, --max-data-bytes
};

struct RouteInfo {
  std::string method;
  std::string pattern;  // /api/gains/{controller}
};

class Server {
 public:
  explicit Server(ServerOptions options);  // binds; throws std::runtime_error on failure
  ~Server();
  // Serves until stop() or SIGINT/SIGTERM.
  void run();
  void stop();
  unsigned short port() const;
  const std::string& token() const;  // empty when no token is required
  std::vector<RouteInfo> routes() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace auvtune::server
