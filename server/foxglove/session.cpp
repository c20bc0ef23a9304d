#include "foxglove/session.hpp"

#include "foxglove/hub.hpp"
#include "http/responses.hpp"
#include "io/json_text.hpp"

namespace auvtune::server::foxglove {

Session::Session(tcp::socket socket, Server::Impl& srv, std::shared_ptr<ConnectionSlot> slot,
                 std::string id)
    : ws_(std::move(socket)), srv_(srv), slot_(std::move(slot)), id_(std::move(id)) {}

void Session::run(Request req) {
  ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
  // Beast refuses (close 1009) past kBodyLimit; between kWsMessageLimit and that a message is
  // read, refused with a status, and the connection stays.
  ws_.read_message_max(kBodyLimit);
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
    res.set(http::field::server, "auvtune");
    res.set(http::field::sec_websocket_protocol, kSubprotocol);
    res.set("X-Content-Type-Options", "nosniff");
    res.set("X-Frame-Options", "DENY");
  }));
  ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
}

std::optional<std::uint32_t> Session::subscription(Channel c) const {
  const auto it = by_channel_.find(c);
  if (it == by_channel_.end()) return std::nullopt;
  return it->second;
}

void Session::on_accept(beast::error_code ec) {
  if (ec) return finish();
  open_ = true;
  srv_.foxglove->add(shared_from_this());
  srv_.foxglove->greet(*this);
  read();
}

void Session::read() {
  ws_.async_read(buffer_,
                 [self = shared_from_this()](beast::error_code ec, size_t) { self->on_read(ec); });
}

void Session::on_read(beast::error_code ec) {
  if (ec) return finish();  // closed, timed out, too big (Beast closed with 1009), or a violation
  const bool binary = ws_.got_binary();
  std::string data = beast::buffers_to_string(buffer_.data());
  buffer_.consume(buffer_.size());
  if (data.size() > kWsMessageLimit) {
    error("a message of " + std::to_string(data.size()) + " bytes is too large; valid: at most " +
          std::to_string(kWsMessageLimit) + " bytes (past " + std::to_string(kBodyLimit) +
          " the connection is closed)");
  } else if (binary) {
    handle_binary(data);
  } else {
    handle_text(data);
  }
  if (open_) read();
}

void Session::handle_text(const std::string& text) {
  Json m;
  try {
    m = io::parse_json(text);
  } catch (const io::JsonTextError& e) {
    return error(std::string("the message is not JSON this server reads: ") + e.what());
  }
  if (!m.is_object() || !m.contains("op") || !m["op"].is_string())
    return error("a text message is a JSON object with a string \"op\"");
  const std::string op = m["op"];
  if (op == "subscribe") return on_subscribe(m);
  if (op == "unsubscribe") return on_unsubscribe(m);
  if (op == "getParameters") return on_get_parameters(m);
  if (op == "setParameters") return on_set_parameters(m);
  if (op == "subscribeParameterUpdates") return on_parameter_subscription(m, true);
  if (op == "unsubscribeParameterUpdates") return on_parameter_subscription(m, false);
  if (op == "advertise" || op == "unadvertise")
    return error(
        "op " + op +
        " (client publishing) is not supported: the server has no clientPublish capability");
  error("op " + m["op"].dump() +
        " is not known; valid: subscribe, unsubscribe, getParameters, setParameters, "
        "subscribeParameterUpdates, unsubscribeParameterUpdates");
}

namespace {

// A whole number in [0, 2^32), as the ids of the protocol are.
bool u32(const Json& v) {
  return v.is_number_integer() && v.get<long long>() >= 0 && v.get<long long>() <= 0xffffffffLL;
}

// A list of strings (parameter names); nullopt if it is not one.
std::optional<std::vector<std::string>> names_of(const Json& m, const char* key) {
  std::vector<std::string> out;
  if (!m.contains(key)) return out;
  const Json& v = m[key];
  if (!v.is_array()) return std::nullopt;
  for (const Json& n : v) {
    if (!n.is_string()) return std::nullopt;
    out.push_back(n.get<std::string>());
  }
  return out;
}

std::optional<std::string> request_id(const Json& m) {
  if (m.contains("id") && m["id"].is_string()) return m["id"].get<std::string>();
  return std::nullopt;
}

}  // namespace

void Session::on_subscribe(const Json& m) {
  if (!m.contains("subscriptions") || !m["subscriptions"].is_array())
    return error(
        "subscribe: subscriptions is missing or not an array; valid: [{\"id\": u32, \"channelId\": "
        "u32}, ...]");
  for (const Json& s : m["subscriptions"]) {
    if (!s.is_object() || !s.contains("id") || !u32(s["id"]) || !s.contains("channelId") ||
        !s["channelId"].is_number_integer()) {
      error("subscribe: " + s.dump() + " is not {\"id\": u32, \"channelId\": u32}");
      continue;
    }
    const auto sub = s["id"].get<std::uint32_t>();
    const auto ch = channel_of_id(
        s["channelId"].get<long long>() < 0 ? 0 : s["channelId"].get<std::uint64_t>());
    if (!ch) {
      error("subscribe: channelId " + s["channelId"].dump() + " is not advertised; valid: 1 to " +
            std::to_string(io::foxglove::kChannelCount));
      continue;
    }
    if (subs_.count(sub)) {
      error("subscribe: subscription id " + std::to_string(sub) +
            " is in use; unsubscribe it first");
      continue;
    }
    if (by_channel_.count(*ch)) {
      error("subscribe: channel " + std::to_string(channel_id(*ch)) +
            " is already subscribed (subscription " + std::to_string(by_channel_[*ch]) +
            "); a client has one subscription per channel");
      continue;
    }
    subs_[sub] = *ch;
    by_channel_[*ch] = sub;
    srv_.foxglove->subscribed(*this, *ch);
  }
}

void Session::on_unsubscribe(const Json& m) {
  if (!m.contains("subscriptionIds") || !m["subscriptionIds"].is_array())
    return error("unsubscribe: subscriptionIds is missing or not an array of u32");
  for (const Json& v : m["subscriptionIds"]) {
    const auto it = u32(v) ? subs_.find(v.get<std::uint32_t>()) : subs_.end();
    if (it == subs_.end()) {
      error("unsubscribe: " + v.dump() + " is not one of this client's subscriptions");
      continue;
    }
    by_channel_.erase(it->second);
    subs_.erase(it);
  }
}

void Session::on_get_parameters(const Json& m) {
  const auto names = names_of(m, "parameterNames");
  if (!names) return error("getParameters: parameterNames is not an array of strings");
  Json all = srv_.foxglove->parameters();
  Json out = Json::array();
  std::vector<std::string> unknown;
  for (const std::string& n : *names) {
    bool found = false;
    for (const Json& p : all)
      if (p["name"] == n) out.push_back(p), found = true;
    if (!found) unknown.push_back(n);
  }
  if (names->empty()) out = std::move(all);
  if (!unknown.empty()) {
    std::string list;
    for (const auto& n : unknown) list += (list.empty() ? "" : ", ") + n;
    send_json(status(
        kWarning,
        "getParameters: no parameter " + list +
            "; valid: controllers.active, controllers.pid.*, controllers.adaptive.*, setpoint.*"));
  }
  send_json(parameter_values(std::move(out), request_id(m)));
}

void Session::on_set_parameters(const Json& m) {
  const auto id = request_id(m);
  std::vector<std::string> names;
  // The answer to a set: the values now of the parameters named, changed or not.
  auto answer = [weak = weak_from_this(), id](std::vector<std::string> names) {
    auto self = weak.lock();
    if (!self) return;
    Json out = Json::array();
    for (const Json& p : self->srv_.foxglove->parameters())
      if (std::find(names.begin(), names.end(), p["name"].get<std::string>()) != names.end())
        out.push_back(p);
    self->send_json(parameter_values(std::move(out), id));
  };
  if (!m.contains("parameters") || !m["parameters"].is_array()) {
    error("setParameters: parameters is missing or not an array of {\"name\", \"value\"}");
    return answer({});
  }
  Json set = Json::object();
  for (const Json& p : m["parameters"]) {
    if (!p.is_object() || !p.contains("name") || !p["name"].is_string()) {
      error("setParameters: " + p.dump() +
            " is not {\"name\": string, \"value\": ...}; nothing was changed");
      return answer(names);
    }
    const std::string name = p["name"];
    names.push_back(name);
    if (!p.contains("value") || p["value"].is_null()) {
      error("setParameters: " + name +
            " has no value; live parameters cannot be unset; nothing was changed");
      return answer(names);
    }
    if (p.contains("type") && p["type"] == "byte_array") {
      error("setParameters: " + name + " is not a byte_array; nothing was changed");
      return answer(names);
    }
    set[name] = p["value"];
  }
  auto ex = ws_.get_executor();
  srv_.live->post({"set_parameters",
                   {{"parameters", set}},
                   "foxglove:" + id_,
                   [weak = weak_from_this(), ex, answer, names](CommandResult r) {
                     asio::post(ex, [weak, answer, names, r = std::move(r)] {
                       auto self = weak.lock();
                       if (!self) return;
                       if (!r.ok)
                         self->error("setParameters refused, nothing was changed: " +
                                     (r.error.field.empty() ? "" : r.error.field + ": ") +
                                     r.error.message);
                       answer(names);
                     });
                   }});
}

void Session::on_parameter_subscription(const Json& m, bool subscribe) {
  const auto names = names_of(m, "parameterNames");
  if (!names) return error(std::string(m["op"]) + ": parameterNames is not an array of strings");
  if (names->empty()) {
    if (!subscribe) return param_subs_.clear();
    for (const Json& p : srv_.foxglove->parameters()) param_subs_.insert(p["name"]);
    return;
  }
  for (const auto& n : *names) {
    if (subscribe) {
      param_subs_.insert(n);
    } else {
      param_subs_.erase(n);
    }
  }
}

void Session::handle_binary(const std::string& frame) {
  std::string why;
  const auto r = parse_service_call(frame, why);
  if (!r) return error(why);
  const auto svc = service_of_id(r->service);
  if (!svc)
    return service_failure(r->service, r->call,
                           "service " + std::to_string(r->service) +
                               " is not advertised; valid: 1 to " + std::to_string(kServiceCount));
  if (r->encoding != "json")
    return service_failure(r->service, r->call,
                           "encoding " + r->encoding + " is not supported; valid: json");
  Json request = Json::object();
  if (!r->payload.empty()) {
    try {
      request = io::parse_json(std::string(r->payload));
    } catch (const io::JsonTextError& e) {
      return service_failure(r->service, r->call,
                             std::string("the request is not JSON: ") + e.what());
    }
  }
  if (!request.is_object())
    return service_failure(r->service, r->call, "the request is not a JSON object");
  call_service(*r, std::move(request));
}

void Session::service_failure(std::uint32_t service, std::uint32_t call,
                              const std::string& message) {
  send_json({{"op", "serviceCallFailure"},
             {"serviceId", service},
             {"callId", call},
             {"message", message}});
}

void Session::call_service(const ServiceCallRequest& r, Json request) {
  const Service svc = *service_of_id(r.service);
  const std::uint32_t service = r.service, call = r.call;
  auto respond = [weak = weak_from_this(), service, call](Json body) {
    auto self = weak.lock();
    if (!self) return;
    body["ok"] = true;
    self->send_binary(std::make_shared<const std::string>(
        service_call_response(service, call, "json", body.dump())));
  };
  if (svc == Service::kSnapshot) {
    return srv_.foxglove_snapshot(
        request, [weak = weak_from_this(), respond, service, call](bool ok, Json body) {
          auto self = weak.lock();
          if (!self) return;
          if (ok) return respond(std::move(body));
          self->service_failure(service, call, body.value("message", "snapshot failed"));
        });
  }
  auto ex = ws_.get_executor();
  srv_.live->post({service_name(svc), std::move(request), "foxglove:" + id_,
                   [weak = weak_from_this(), ex, respond, svc, service, call](CommandResult res) {
                     asio::post(ex, [weak, respond, svc, service, call, res = std::move(res)] {
                       auto self = weak.lock();
                       if (!self) return;
                       if (!res.ok)
                         return self->service_failure(
                             service, call,
                             (res.error.field.empty() ? "" : res.error.field + ": ") +
                                 res.error.message);
                       Json body = res.body;
                       // The reset event came before this answer: the hub has the new run's id.
                       if (svc == Service::kReset)
                         body["sessionId"] = self->srv_.foxglove->session_id();
                       respond(std::move(body));
                     });
                   }});
}

void Session::send_data(Channel c, std::uint64_t t_ns,
                        const std::shared_ptr<const std::string>& payload) {
  const auto sub = subscription(c);
  if (!sub || !open_) return;
  Item it;
  it.header = message_data_header(*sub, t_ns);
  it.header_len = kMessageDataHeader;
  it.body = payload;
  it.binary = true;
  it.droppable = true;
  push(std::move(it));
}

void Session::send_time(const std::shared_ptr<const std::string>& frame) {
  if (!open_) return;
  Item it;
  it.body = frame;
  it.binary = true;
  it.droppable = true;
  push(std::move(it));
}

void Session::send_json(const Json& j) {
  if (!open_) return;
  Item it;
  it.body =
      std::make_shared<const std::string>(j.dump(-1, ' ', false, Json::error_handler_t::replace));
  push(std::move(it));
}

void Session::send_binary(std::shared_ptr<const std::string> frame) {
  if (!open_) return;
  Item it;
  it.body = std::move(frame);
  it.binary = true;
  push(std::move(it));
}

void Session::push(Item it) {
  if (it.droppable) {
    if (queued_droppable_ >= kMaxQueuedDroppable) {
      // The oldest droppable frame goes: a stalled client loses data, never the simulation time.
      for (auto q = queue_.begin(); q != queue_.end(); ++q) {
        if (q->droppable) {
          queue_.erase(q);
          --queued_droppable_;
          ++dropped_;
          break;
        }
      }
    }
    ++queued_droppable_;
  } else if (queue_.size() - queued_droppable_ >= kMaxQueuedControl) {
    return close(websocket::close_code::policy_error);
  }
  queue_.push_back(std::move(it));
  pump();
}

void Session::pump() {
  if (writing_ || queue_.empty() || !open_) return;
  if (dropped_ != dropped_reported_) {
    // Said once per burst of losses, ahead of what is still queued.
    Item note;
    note.body = std::make_shared<const std::string>(
        status(kWarning, "this client reads too slowly: " + std::to_string(dropped_) +
                             " messages dropped so far (the oldest queued go first)")
            .dump());
    dropped_reported_ = dropped_;
    queue_.push_front(std::move(note));
  }
  inflight_ = std::move(queue_.front());
  queue_.pop_front();
  if (inflight_.droppable) --queued_droppable_;
  writing_ = true;
  ws_.binary(inflight_.binary);
  const std::array<asio::const_buffer, 2> buffers = {
      asio::buffer(inflight_.header.data(), inflight_.header_len), asio::buffer(*inflight_.body)};
  ws_.async_write(buffers, [self = shared_from_this()](beast::error_code ec, size_t) {
    self->writing_ = false;
    self->inflight_ = {};
    if (ec) return self->finish();
    self->pump();
  });
}

void Session::close(websocket::close_code code) {
  if (!open_) return;
  open_ = false;
  queue_.clear();
  queued_droppable_ = 0;
  ws_.async_close(code, [self = shared_from_this()](beast::error_code) { self->finish(); });
}

void Session::finish() {
  open_ = false;
  srv_.foxglove->remove(shared_from_this());
  slot_.reset();  // the connection's slot is free again
}

}  // namespace auvtune::server::foxglove
