// One Foxglove WebSocket client on /foxglove (PROTOCOL.md "Foxglove WebSocket"): its
// subscriptions and parameter subscriptions, the ops it sends, and a bounded queue in which data
// and time frames are droppable (the oldest goes first; a client is told how many it lost) and
// JSON answers and service responses are not (a client owing kMaxQueuedControl of them is
// closed). The simulation never waits for a client. I/O thread only.
#pragma once

#include <array>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "foxglove/protocol.hpp"
#include "server_impl.hpp"

namespace auvtune::server::foxglove {

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, Server::Impl& srv, std::shared_ptr<ConnectionSlot> slot,
          std::string id);
  void run(Request req);

  const std::string& id() const { return id_; }
  // The client's subscription to channel c, if it has one.
  std::optional<std::uint32_t> subscription(Channel c) const;
  bool subscribed_to_parameter(const std::string& name) const {
    return param_subs_.count(name) > 0;
  }

  // A message on channel c (nothing when the client is not subscribed to it). Droppable.
  void send_data(Channel c, std::uint64_t t_ns, const std::shared_ptr<const std::string>& payload);
  void send_time(const std::shared_ptr<const std::string>& frame);  // droppable
  void send_json(const Json& j);                                    // never dropped
  void send_binary(std::shared_ptr<const std::string> frame);       // never dropped

  // Messages (data and time frames) this client has lost to a full queue.
  long dropped() const { return dropped_; }

  static constexpr std::size_t kMaxQueuedDroppable = 512;  // ~1 s of every channel at 100 Hz

 private:
  struct Item {
    std::array<char, kMessageDataHeader> header{};
    std::uint8_t header_len = 0;
    std::shared_ptr<const std::string> body;
    bool binary = false;
    bool droppable = false;
  };
  void on_accept(beast::error_code ec);
  void read();
  void on_read(beast::error_code ec);
  void handle_text(const std::string& text);
  void handle_binary(const std::string& frame);
  void on_subscribe(const Json& m);
  void on_unsubscribe(const Json& m);
  void on_get_parameters(const Json& m);
  void on_set_parameters(const Json& m);
  void on_parameter_subscription(const Json& m, bool subscribe);
  void call_service(const ServiceCallRequest& r, Json request);
  void service_failure(std::uint32_t service, std::uint32_t call, const std::string& message);
  void error(const std::string& message) { send_json(status(kError, message)); }
  void push(Item it);
  void pump();
  void close(websocket::close_code code);
  void finish();

  websocket::stream<beast::tcp_stream> ws_;
  Server::Impl& srv_;
  std::shared_ptr<ConnectionSlot> slot_;
  std::string id_;
  beast::flat_buffer buffer_;
  std::map<std::uint32_t, Channel> subs_;  // subscription id -> channel
  std::map<Channel, std::uint32_t> by_channel_;
  std::set<std::string> param_subs_;
  std::deque<Item> queue_;
  Item inflight_;
  std::size_t queued_droppable_ = 0;
  long dropped_ = 0;
  long dropped_reported_ = 0;
  bool writing_ = false;
  bool open_ = false;
};

}  // namespace auvtune::server::foxglove
