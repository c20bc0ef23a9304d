// One WebSocket client (PROTOCOL.md "WebSocket"): the auth exchange, its commands, and a bounded
// queue where state batches are droppable (the oldest goes, counted and reported) and acks and
// events are not (a client owing kMaxQueuedControl of them is closed). I/O thread only.
#pragma once

#include <deque>
#include <memory>
#include <string>

#include "http/responses.hpp"
#include "io/json_text.hpp"
#include "server_impl.hpp"

namespace auvtune::server {

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, Server::Impl& srv, std::shared_ptr<ConnectionSlot> slot, std::string id)
      : ws_(std::move(socket)), srv_(srv), slot_(std::move(slot)), id_(std::move(id)), auth_timer_(ws_.get_executor()) {}

  const std::string& id() const { return id_; }
  int decimation() const { return decimation_; }
  bool authed() const { return authed_; }

  void run(Request req, bool authed) {
    authed_ = authed;
    if (!authed_) {
      // Until it authenticates a socket counts against its own small budget and gets nothing
      // but the auth exchange; it has ws_auth_timeout_s to send the token.
      ++srv_.unauthenticated_ws;
      waiting_auth_ = true;
      auth_timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(srv_.opt.ws_auth_timeout_s)));
      auth_timer_.async_wait([weak = std::weak_ptr<WsSession>(shared_from_this())](beast::error_code ec) {
        auto self = weak.lock();
        if (ec || !self || self->authed_) return;
        self->reply_error(nullptr, 401, "unauthorized", "no {\"type\": \"auth\"} in time; closing", "token");
        self->close(websocket::close_code::policy_error);
      });
    }
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(kWsMessageLimit);
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::server, "auvtune");
      res.set("X-Content-Type-Options", "nosniff");
      res.set("X-Frame-Options", "DENY");
      res.set("Content-Security-Policy", kCsp);
    }));
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  // State batches are droppable: a full queue loses its oldest batch, counted and reported.
  void send_state(std::shared_ptr<const std::string> text) {
    if (!open_ || !authed_) return;
    if (queued_states_ >= kMaxQueuedStateBatches) {
      for (auto it = queue_.begin(); it != queue_.end(); ++it) {
        if (it->droppable) {
          queue_.erase(it);
          --queued_states_;
          ++dropped_;
          drop_notice_ = true;
          break;
        }
      }
    }
    queue_.push_back({std::move(text), true});
    ++queued_states_;
    pump();
  }

  // Acks, errors and events are never dropped; a client that lets too many pile up is closed.
  void send_control(std::shared_ptr<const std::string> text) {
    if (!open_) return;
    if (queue_.size() - queued_states_ >= kMaxQueuedControl) {
      close(websocket::close_code::policy_error);
      return;
    }
    queue_.push_back({std::move(text), false});
    pump();
  }
  void send_control(const Json& j) { send_control(std::make_shared<const std::string>(dump(j))); }

 private:
  struct Item {
    std::shared_ptr<const std::string> text;
    bool droppable;
  };

  void on_accept(beast::error_code ec) {
    if (ec) return finish();
    open_ = true;
    srv_.clients.insert(shared_from_this());
    if (authed_) send_control(srv_.hello(id_));
    read();
  }

  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t) {
      self->on_read(ec);
    });
  }

  void on_read(beast::error_code ec) {
    if (ec) return finish();  // closed, timed out, or a protocol violation Beast answered
    const std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    handle(text);
    if (open_) read();
  }

  void reply_error(const Json& id, int status, const std::string& code, const std::string& msg,
                   const std::string& field) {
    Json e = error_json(code, msg, field);
    e["type"] = "error";
    e["id"] = id;
    e["status"] = status;
    send_control(e);
  }

  void handle(const std::string& text) {
    Json m;
    try {
      m = io::parse_json(text);
    } catch (const io::JsonTextError& e) {
      return reply_error(nullptr, 400, "malformed", std::string("the message is not JSON this server reads: ") + e.what(), "");
    }
    if (!m.is_object() || !m.contains("type") || !m["type"].is_string())
      return reply_error(m.is_object() && m.contains("id") ? m["id"] : Json(nullptr), 400,
                         "malformed", "a message is an object with a string \"type\"", "type");
    const std::string type = m["type"];
    const Json id = m.contains("id") ? m["id"] : Json(nullptr);
    if (!authed_) {
      if (type == "auth" && m.contains("token") && m["token"].is_string() &&
          constant_time_equal(m["token"].get<std::string>(), srv_.token)) {
        authenticated();
        send_control(srv_.hello(id_));
        return;
      }
      reply_error(id, 401, "unauthorized", "send {\"type\": \"auth\", \"token\": ...} first", "token");
      return close(websocket::close_code::policy_error);
    }
    if (type == "stream") {
      const Json& r = m.contains("rate_hz") ? m["rate_hz"] : Json();
      // The rate actually streamed, not the --stream-rate asked for: with --stream-rate 2000 at
      // a 1 kHz control rate the stream is 1000 Hz, and a client asking for 1000 gets all of it.
      const double max_rate = srv_.live->streamed_rate_hz();
      if (!r.is_number() || !std::isfinite(r.get<double>()) || r.get<double>() < 1.0 ||
          r.get<double>() > max_rate) {
        return reply_error(id, 422, "invalid",
                           "rate_hz = " + r.dump() + " is out of range; valid: [1, " +
                               std::to_string(static_cast<int>(max_rate)) + "] Hz",
                           "rate_hz");
      }
      decimation_ = std::max(1, static_cast<int>(std::lround(max_rate / r.get<double>())));
      return send_control(Json{{"type", "ack"}, {"id", id}, {"rate_hz", max_rate / decimation_}});
    }
    Json body = m;
    body.erase("type");
    body.erase("id");
    if (type == "set_gains" && !body.contains("controller"))
      return reply_error(id, 422, "invalid", "controller is missing; valid: pid, adaptive", "controller");
    std::weak_ptr<WsSession> weak = shared_from_this();
    asio::any_io_executor ex = ws_.get_executor();
    srv_.live->post({type, body, id_, [weak, ex, id](CommandResult r) {
                       asio::post(ex, [weak, id, r = std::move(r)] {
                         auto self = weak.lock();
                         if (!self) return;
                         if (r.ok) {
                           Json ack = r.body;
                           ack["type"] = "ack";
                           ack["id"] = id;
                           self->send_control(ack);
                         } else {
                           self->reply_error(id, r.error.status, r.error.code, r.error.message,
                                             r.error.field);
                         }
                       });
                     }});
  }

  void pump() {
    if (writing_ || queue_.empty() || !open_) return;
    if (drop_notice_) {
      drop_notice_ = false;
      queue_.push_front({std::make_shared<const std::string>(
                             dump(Json{{"type", "dropped"}, {"count", dropped_}})),
                         false});
    }
    inflight_ = std::move(queue_.front());
    queue_.pop_front();
    if (inflight_.droppable) --queued_states_;
    writing_ = true;
    ws_.text(true);
    ws_.async_write(asio::buffer(*inflight_.text),
                    [self = shared_from_this()](beast::error_code ec, size_t) {
                      self->writing_ = false;
                      self->inflight_ = {};
                      if (ec) return self->finish();
                      self->pump();
                    });
  }

  void close(websocket::close_code code) {
    if (!open_) return;
    open_ = false;
    queue_.clear();
    queued_states_ = 0;
    ws_.async_close(code, [self = shared_from_this()](beast::error_code) { self->finish(); });
  }

  void authenticated() {
    authed_ = true;
    stop_waiting_auth();
  }

  void stop_waiting_auth() {
    if (!waiting_auth_) return;
    waiting_auth_ = false;
    --srv_.unauthenticated_ws;
    auth_timer_.cancel();
  }

  void finish() {
    open_ = false;
    srv_.clients.erase(shared_from_this());
    stop_waiting_auth();
    slot_.reset();  // the connection's slot is free again
  }

  websocket::stream<beast::tcp_stream> ws_;
  Server::Impl& srv_;
  std::shared_ptr<ConnectionSlot> slot_;
  std::string id_;
  asio::steady_timer auth_timer_;
  beast::flat_buffer buffer_;
  std::deque<Item> queue_;
  Item inflight_;
  size_t queued_states_ = 0;
  long dropped_ = 0;
  bool drop_notice_ = false;
  bool writing_ = false;
  bool open_ = false;
  bool authed_ = false;
  bool waiting_auth_ = false;  // counted in srv_.unauthenticated_ws
  int decimation_ = 1;
};

}  // namespace auvtune::server
