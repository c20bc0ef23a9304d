#include "http/session.hpp"

#include <sstream>

#include "foxglove/session.hpp"
#include "http/body.hpp"
#include "http/security.hpp"
#include "http/ws_session.hpp"

namespace auvtune::server {
namespace {

class HttpSession : public HttpSessionBase {
 public:
  HttpSession(tcp::socket socket, Server::Impl& srv, std::shared_ptr<ConnectionSlot> slot, bool reserved_only)
      : stream_(std::move(socket)), srv_(srv), slot_(std::move(slot)), reserved_only_(reserved_only) {
    beast::error_code ec;
    // Small acks behind unacknowledged batches would otherwise wait for the peer's delayed
    // ACK (Nagle): 40 ms on loopback, measured.
    stream_.socket().set_option(tcp::no_delay(true), ec);
    const auto ep = stream_.socket().remote_endpoint(ec);
    who_ = ec ? "rest" : "rest:" + ep.address().to_string() + ":" + std::to_string(ep.port());
  }

  void start() { read(); }
  std::string who() const override { return who_; }
  asio::any_io_executor executor() override { return stream_.get_executor(); }

  void send(http::message_generator res) override {
    const bool keep = res.keep_alive();
    stream_.expires_after(kWriteTimeout);  // a reader that stalls is let go
    beast::async_write(stream_, std::move(res),
                       [self = std::static_pointer_cast<HttpSession>(shared_from_this()), keep](
                           beast::error_code ec, size_t) {
                         if (ec) return;
                         if (!keep) {
                           beast::error_code ignored;
                           self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                           return;
                         }
                         self->read();
                       });
  }

 private:
  // One deadline for the whole request, header and body: a client that trickles bytes
  // (slowloris) holds its slot for request_timeout_s at most.
  void read() {
    stream_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(srv_.opt.request_timeout_s)));
    read_header_bytes();
  }

  // The raw header is read and looked at before Beast parses it: Beast unfolds obsolete line
  // folding silently, and RFC 9112 (5.2) lets a server refuse it, which is safer than two
  // parties reading one header differently.
  void read_header_bytes() {
    const std::string_view have(static_cast<const char*>(buffer_.data().data()), buffer_.size());
    size_t start = 0;
    while (have.substr(start, 2) == "\r\n") start += 2;  // empty lines before a request are allowed
    const auto end = have.find("\r\n\r\n", start);
    if (end != std::string_view::npos) {
      const std::string_view header = have.substr(start, end + 2 - start);
      if (header.find("\r\n ") != std::string_view::npos || header.find("\r\n\t") != std::string_view::npos) {
        return send(json_response(http::status::bad_request,
                                  error_json("malformed", "a header line is folded (obs-fold); valid: one line a field", ""),
                                  11, false));
      }
      return parse();
    }
    if (have.size() > kHeaderLimit) return on_read(http::error::header_limit);
    stream_.async_read_some(buffer_.prepare(4096),
                            [self = std::static_pointer_cast<HttpSession>(shared_from_this())](
                                beast::error_code ec, size_t n) {
                              self->buffer_.commit(n);
                              if (ec) return self->on_read(ec);
                              self->read_header_bytes();
                            });
  }

  void parse() {
    parser_.emplace();
    parser_->body_limit(kBodyLimit);
    parser_->header_limit(kHeaderLimit);
    http::async_read(stream_, buffer_, *parser_,
                     [self = std::static_pointer_cast<HttpSession>(shared_from_this())](
                         beast::error_code ec, size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec == http::error::body_limit) {
      return send(json_response(http::status::payload_too_large,
                                error_json("too_large", "the request body exceeds 1 MiB", ""), 11,
                                false));
    }
    if (ec == http::error::header_limit) {
      return send(json_response(http::status::request_header_fields_too_large,
                                error_json("too_large", "the request headers exceed 16 KiB", ""), 11,
                                false));
    }
    if (ec) {
      if (ec != http::error::end_of_stream && ec != beast::error::timeout &&
          ec != asio::error::connection_reset && ec != asio::error::eof) {
        // A malformed request line or header: answer once, then hang up.
        return send(json_response(http::status::bad_request,
                                  error_json("malformed", "malformed HTTP request: " + ec.message(), ""),
                                  11, false));
      }
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      return;
    }
    Request req = parser_->release();
    // The last slots are kept for clients that prove the token: an unproven request there
    // is turned away as if the server were full.
    if (reserved_only_ && !srv_.authenticated(req)) {
      return send(json_response(http::status::service_unavailable,
                                error_json("busy", "too many connections; retry later", ""), req.version(), false));
    }
    if (websocket::is_upgrade(req)) return upgrade(std::move(req));
    dispatch(std::move(req));
  }

  void upgrade(Request req) {
    const std::string target(req.target());
    const std::string path = target.substr(0, target.find('?'));
    if (path == "/foxglove") return upgrade_foxglove(std::move(req));
    if (path != "/ws") {
      return send(json_response(http::status::not_found, error_json("not_found", "no WebSocket at " + path, ""),
                                req.version(), false));
    }
    if (auto err = srv_.check_host_origin(req, true)) {
      return send(json_response(err->status, error_json(err->code, err->message, err->field),
                                req.version(), false));
    }
    const auto t = query_param(target, "token");
    if (!srv_.token.empty() && t && !constant_time_equal(*t, srv_.token)) {
      return send(json_response(http::status::unauthorized,
                                error_json("unauthorized", "wrong token", "token"), req.version(), false));
    }
    const bool authed = srv_.authenticated(req);
    if (!authed && srv_.unauthenticated_ws >= srv_.opt.max_unauthenticated_ws) {
      return send(json_response(http::status::service_unavailable,
                                error_json("busy",
                                           "too many WebSockets waiting to authenticate (at most " +
                                               std::to_string(srv_.opt.max_unauthenticated_ws) + "); retry later",
                                           "token"),
                                req.version(), false));
    }
    stream_.expires_never();
    auto ws = std::make_shared<WsSession>(stream_.release_socket(), srv_, std::move(slot_),
                                          "s-" + std::to_string(++srv_.session_counter) + "-" + random_hex(4));
    ws->run(std::move(req), authed);
  }

  // The Foxglove WebSocket protocol (issue 15): the same Host and Origin checks as /ws; the
  // subprotocol must be offered; and since Foxglove clients can send no header nor an auth
  // message, off loopback the token comes with the upgrade (?token=, the cookie or the bearer
  // header) or the upgrade is refused.
  void upgrade_foxglove(Request req) {
    auto refuse = [&](http::status st, const std::string& code, const std::string& msg,
                      const std::string& field) {
      send(json_response(st, error_json(code, msg, field), req.version(), false));
    };
    if (auto err = srv_.check_host_origin(req, true))
      return refuse(err->status, err->code, err->message, err->field);
    bool offered = false;
    for (auto it = req.find(http::field::sec_websocket_protocol);
         it != req.end() && it->name() == http::field::sec_websocket_protocol; ++it) {
      std::stringstream ss{std::string(it->value())};
      for (std::string p; std::getline(ss, p, ',');) {
        const auto b = p.find_first_not_of(" \t"), e = p.find_last_not_of(" \t");
        if (b != std::string::npos && p.substr(b, e - b + 1) == foxglove::kSubprotocol)
          offered = true;
      }
    }
    if (!offered)
      return refuse(http::status::bad_request, "bad_subprotocol",
                    std::string("Sec-WebSocket-Protocol does not offer ") + foxglove::kSubprotocol +
                        "; valid: " + foxglove::kSubprotocol,
                    "Sec-WebSocket-Protocol");
    if (!srv_.authenticated(req))
      return refuse(
          http::status::unauthorized, "unauthorized",
          "this server needs its token: ws://HOST:PORT/foxglove?token=TOKEN (printed at start-up)",
          "token");
    stream_.expires_never();
    auto fs = std::make_shared<foxglove::Session>(
        stream_.release_socket(), srv_, std::move(slot_),
        "f-" + std::to_string(++srv_.session_counter) + "-" + random_hex(4));
    fs->run(std::move(req));
  }

  // ?token= on a page load: the token goes into an HttpOnly, SameSite=Strict cookie and the
  // browser is sent to the same URL without it, so the token leaves the address bar and the
  // history, and the page's own requests and WebSocket carry the cookie.
  std::optional<Response> token_redirect(const Request& req, const std::string& target) {
    if (srv_.token.empty() || (req.method() != http::verb::get && req.method() != http::verb::head)) return std::nullopt;
    const auto t = query_param(target, "token");
    if (!t || target.rfind("/api/", 0) == 0) return std::nullopt;
    if (!constant_time_equal(*t, srv_.token)) {
      return json_response(http::status::unauthorized, error_json("unauthorized", "wrong token", "token"),
                           req.version(), req.keep_alive());
    }
    Response res = text_response(http::status::found, "", "text/plain; charset=utf-8", req.version(), req.keep_alive());
    res.set(http::field::location, without_query_param(target, "token"));
    res.set(http::field::set_cookie, std::string(kTokenCookie) + "=" + srv_.token +
                                         "; Path=/; HttpOnly; SameSite=Strict");
    return res;
  }

  void dispatch(Request req) {
    const unsigned version = req.version();
    const bool keep = req.keep_alive();
    auto reply = [&](http::status st, const Json& j) { send(json_response(st, j, version, keep)); };
    std::string target(req.target());
    // Who may ask comes before what is asked: no body is parsed before these checks.
    if (auto err = srv_.check_host_origin(req, false)) {
      return reply(err->status, error_json(err->code, err->message, err->field));
    }
    if (auto redirect = token_redirect(req, target)) return send(std::move(*redirect));
    if (auto err = srv_.check_request(req)) {
      return reply(err->status, error_json(err->code, err->message, err->field));
    }
    const std::string path = target.substr(0, target.find('?'));

    auto route = srv_.router.match(req.method(), path);
    if (route.handler) return (*route.handler)(shared_from_this(), req, route.params);
    const std::string& allow = route.allow;
    if (!allow.empty()) {
      Response res = json_response(http::status::method_not_allowed,
                                   error_json("method_not_allowed",
                                              std::string(req.method_string()) + " is not allowed on " +
                                                  path + "; allowed: " + allow,
                                              ""),
                                   version, keep);
      res.set(http::field::allow, allow);
      return send(std::move(res));
    }
    // Static files, by the allowlist only.
    if (req.method() == http::verb::get || req.method() == http::verb::head) {
      const std::string key = path == "/" ? "/index.html" : path;
      auto it = srv_.static_files.find(key);
      if (it != srv_.static_files.end()) {
        Response res = text_response(http::status::ok, it->second.body, it->second.type, version, keep);
        // Vite names built assets by content hash: those may be cached for good.
        if (key.rfind("/assets/", 0) == 0) res.set(http::field::cache_control, "public, max-age=31536000, immutable");
        if (req.method() == http::verb::head) res.body().clear();
        return send(std::move(res));
      }
    }
    reply(http::status::not_found, error_json("not_found", "nothing at " + path, ""));
  }

  beast::tcp_stream stream_;
  Server::Impl& srv_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::string who_;
  std::shared_ptr<ConnectionSlot> slot_;  // handed to the WebSocket on an upgrade
  bool reserved_only_;
};

}  // namespace

ConnectionSlot::ConnectionSlot(Server::Impl& s, asio::ip::address a) : srv(s), address(std::move(a)) {
  ++srv.connections;
  ++srv.connections_by_address[address];
}

ConnectionSlot::~ConnectionSlot() {
  --srv.connections;
  if (auto it = srv.connections_by_address.find(address); it != srv.connections_by_address.end() && --it->second == 0)
    srv.connections_by_address.erase(it);
}

// Over a limit: a complete 503, then a graceful close (drain what the client sent, so the close
// is not a reset that loses the answer).
void refuse_busy(tcp::socket socket, const std::string& message) {
  auto sock = std::make_shared<tcp::socket>(std::move(socket));
  Response res = json_response(http::status::service_unavailable, error_json("busy", message, ""), 11, false);
  auto text = std::make_shared<std::string>();
  {
    std::ostringstream os;
    os << res;
    *text = os.str();
  }
  asio::async_write(*sock, asio::buffer(*text), [sock, text](beast::error_code ec, size_t) {
    if (ec) return;
    beast::error_code ignored;
    sock->shutdown(tcp::socket::shutdown_send, ignored);
    auto drain = std::make_shared<std::array<char, 4096>>();
    auto timer = std::make_shared<asio::steady_timer>(sock->get_executor(), std::chrono::seconds(2));
    timer->async_wait([sock](beast::error_code) { beast::error_code e; sock->close(e); });
    auto loop = std::make_shared<std::function<void()>>();
    *loop = [sock, drain, timer, loop] {
      sock->async_read_some(asio::buffer(*drain), [sock, drain, timer, loop](beast::error_code e2, size_t) {
        if (e2) {
          timer->cancel();
          *loop = nullptr;  // break the cycle
          return;
        }
        (*loop)();
      });
    };
    (*loop)();
  });
}

void start_http_session(tcp::socket socket, Server::Impl& srv, std::shared_ptr<ConnectionSlot> slot,
                        bool reserved_only) {
  std::make_shared<HttpSession>(std::move(socket), srv, std::move(slot), reserved_only)->start();
}

}  // namespace auvtune::server
