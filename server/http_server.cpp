#include "http_server.hpp"

#include <boost/asio.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "io/atomic_file.hpp"
#include "experiment_store.hpp"
#include "sweep_store.hpp"
#include "render_service.hpp"
#include "report.hpp"
#include "io/json_text.hpp"
#include "io/results_json.hpp"
#include "live_sim.hpp"
#include "openapi.hpp"

namespace auvtune::server {
using io::fsync_directory;
using io::rename_atomic;
using io::write_file_atomic;
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

constexpr int kProtocolVersion = 1;
constexpr size_t kBodyLimit = 1 << 20;          // 1 MiB
constexpr size_t kWsMessageLimit = 64 << 10;    // 64 KiB
constexpr size_t kMaxQueuedStateBatches = 32;   // ~0.6 s of batches per client
constexpr size_t kMaxQueuedControl = 1024;      // acks and events a client may owe
constexpr size_t kHeaderLimit = 16 << 10;       // 16 KiB
constexpr auto kWriteTimeout = std::chrono::seconds(30);
constexpr const char* kTokenCookie = "auvtune_token";
// A report is a standalone page: inline styles and data: images, no scripts.
constexpr const char* kReportCsp = "default-src 'none'; img-src data:; style-src 'unsafe-inline'";
constexpr const char* kCsp =
    "default-src 'self'; connect-src 'self'; img-src 'self' data:; style-src 'self'; "
    "script-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'";

std::string random_hex(size_t bytes) {
  std::random_device rd;  // /dev/urandom on Linux
  std::string out;
  static const char* hex = "0123456789abcdef";
  for (size_t i = 0; i < bytes; ++i) {
    const unsigned b = rd() & 0xff;
    out += hex[b >> 4];
    out += hex[b & 15];
  }
  return out;
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  unsigned diff = a.size() ^ b.size();
  for (size_t i = 0; i < std::max(a.size(), b.size()); ++i)
    diff |= static_cast<unsigned char>(i < a.size() ? a[i] : 0) ^
            static_cast<unsigned char>(i < b.size() ? b[i] : 0);
  return diff == 0;
}

bool is_loopback_host(const std::string& h) {
  if (h == "localhost" || h == "::1" || h == "[::1]") return true;
  boost::system::error_code ec;
  const auto a = asio::ip::make_address(h, ec);
  return !ec && a.is_loopback();
}

// "host:port", "[v6]:port" or "host" -> host (brackets kept off).
// Anything that is not exactly host[:digits] or [v6][:digits] comes back whole, and so fails
// the allowlist.
std::string host_of(std::string_view hostport) {
  const std::string s(hostport);
  auto port_ok = [](const std::string& p) {
    return !p.empty() && p.size() <= 5 && std::all_of(p.begin(), p.end(), ::isdigit);
  };
  if (!s.empty() && s[0] == '[') {
    const auto end = s.find(']');
    if (end == std::string::npos) return s;
    const std::string rest = s.substr(end + 1);
    if (rest.empty() || (rest[0] == ':' && port_ok(rest.substr(1)))) return s.substr(1, end - 1);
    return s;
  }
  const auto colon = s.rfind(':');
  if (colon == std::string::npos) return s;
  return port_ok(s.substr(colon + 1)) ? s.substr(0, colon) : s;
}

// The value of one query parameter, or nullopt.
std::optional<std::string> query_param(const std::string& target, const std::string& name) {
  const auto q = target.find('?');
  if (q == std::string::npos) return std::nullopt;
  std::stringstream ss(target.substr(q + 1));
  for (std::string kv; std::getline(ss, kv, '&');) {
    const auto eq = kv.find('=');
    if (kv.substr(0, eq) == name) return eq == std::string::npos ? "" : kv.substr(eq + 1);
  }
  return std::nullopt;
}

// The query without one parameter: "/x?token=T&a=1" -> "/x?a=1", "/?token=T" -> "/".
std::string without_query_param(const std::string& target, const std::string& name) {
  const auto q = target.find('?');
  if (q == std::string::npos) return target;
  std::string kept;
  std::stringstream ss(target.substr(q + 1));
  for (std::string kv; std::getline(ss, kv, '&');)
    if (kv.substr(0, kv.find('=')) != name) kept += (kept.empty() ? "" : "&") + kv;
  return target.substr(0, q) + (kept.empty() ? "" : "?" + kept);
}

// The value of one cookie of the request's Cookie headers, or nullopt.
std::optional<std::string> cookie_value(const Request& req, const std::string& name) {
  for (auto it = req.find(http::field::cookie); it != req.end() && it->name() == http::field::cookie; ++it) {
    std::stringstream ss{std::string(it->value())};
    for (std::string kv; std::getline(ss, kv, ';');) {
      const auto b = kv.find_first_not_of(' ');
      if (b == std::string::npos) continue;
      const auto eq = kv.find('=', b);
      if (eq != std::string::npos && kv.substr(b, eq - b) == name) return kv.substr(eq + 1);
    }
  }
  return std::nullopt;
}

// Messages quote what clients sent (a Host header, a path), which need not be UTF-8: replace
// bad bytes instead of letting the serialiser throw.
std::string dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

struct ErrorBody {
  http::status status;
  std::string code, message, field;
};

Json error_json(const std::string& code, const std::string& message, const std::string& field) {
  return {{"error", {{"code", code}, {"message", message},
                     {"field", field.empty() ? Json(nullptr) : Json(field)}}}};
}

template <class Body>
void secure_headers(http::response<Body>& res) {
  res.set(http::field::server, "auvtune");
  res.set("X-Content-Type-Options", "nosniff");
  res.set("X-Frame-Options", "DENY");
  res.set("Content-Security-Policy", kCsp);
  res.set(http::field::cache_control, "no-store");
}

Response text_response(http::status st, std::string body, const std::string& type, unsigned version,
                       bool keep_alive) {
  Response res{st, version};
  secure_headers(res);
  res.set(http::field::content_type, type);
  res.keep_alive(keep_alive);
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

Response json_response(http::status st, const Json& j, unsigned version, bool keep_alive) {
  return text_response(st, dump(j), "application/json", version, keep_alive);
}

// An exception out of a handler's work. A full or read-only disk is the server's state, not a
// bug: 507 and 503 with a message that says so, as for any other client-visible condition.
Response failure_response(const std::exception& e, unsigned version, bool keep_alive) {
  if (const auto* se = dynamic_cast<const std::system_error*>(&e)) {
    const int err = se->code().value();
    if (se->code().category() == std::generic_category() || se->code().category() == std::system_category()) {
      if (err == ENOSPC || err == EDQUOT)
        return json_response(http::status::insufficient_storage,
                             error_json("disk_full", std::string("the data folder's disk is full: ") + e.what(), ""),
                             version, keep_alive);
      if (err == EROFS || err == EACCES || err == EPERM)
        return json_response(http::status::service_unavailable,
                             error_json("read_only",
                                        std::string("the data folder is read-only or not writable: ") + e.what(), ""),
                             version, keep_alive);
    }
  }
  return json_response(http::status::internal_server_error, error_json("internal", e.what(), ""), version,
                       keep_alive);
}

// A stored file, streamed from disk a buffer at a time (a result's CSV can be hundreds of MB);
// nullopt if it cannot be opened (it may have been deleted a moment ago).
std::optional<http::response<http::file_body>> file_response(const std::filesystem::path& path,
                                                             const std::string& type, unsigned version,
                                                             bool keep_alive) {
  beast::error_code ec;
  http::file_body::value_type file;
  file.open(path.c_str(), beast::file_mode::scan, ec);
  if (ec) return std::nullopt;
  http::response<http::file_body> res{http::status::ok, version};
  secure_headers(res);
  res.set(http::field::content_type, type);
  res.keep_alive(keep_alive);
  res.body() = std::move(file);
  res.prepare_payload();
  return res;
}

std::string content_type_for(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json" || e == ".map") return "application/json";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".png") return "image/png";
  if (e == ".ico") return "image/x-icon";
  if (e == ".woff2") return "font/woff2";
  if (e == ".txt") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

struct StaticFile {
  std::string body, type;
};

// The allowlist: every regular file under the web build output, read once at start-up. No
// request ever reaches the filesystem through a path it spelled.
std::map<std::string, StaticFile> load_static(const std::filesystem::path& root) {
  std::map<std::string, StaticFile> files;
  std::error_code ec;
  if (root.empty() || !std::filesystem::is_directory(root, ec)) return files;
  for (auto it = std::filesystem::recursive_directory_iterator(root, ec);
       it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    if (ec || !it->is_regular_file()) continue;
    std::ifstream in(it->path(), std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string url = "/" + std::filesystem::relative(it->path(), root).generic_string();
    files[url] = {ss.str(), content_type_for(it->path())};
  }
  return files;
}

// The HTTP side of a connection; a WebSocket upgrade hands the socket over.
class HttpSessionBase : public std::enable_shared_from_this<HttpSessionBase> {
 public:
  virtual ~HttpSessionBase() = default;
  // Any response: a string body, or a file streamed from disk (http::file_body).
  virtual void send(http::message_generator res) = 0;
  virtual std::string who() const = 0;
  virtual asio::any_io_executor executor() = 0;
};

class WsSession;

}  // namespace

// A connection's place in the server's counts, by address; given back when the last of its
// HTTP session or its WebSocket lets go of it (all on the I/O thread).
struct ConnectionSlot {
  Server::Impl& srv;
  asio::ip::address address;
  ConnectionSlot(Server::Impl& s, asio::ip::address a);
  ~ConnectionSlot();
  ConnectionSlot(const ConnectionSlot&) = delete;
  ConnectionSlot& operator=(const ConnectionSlot&) = delete;
};

// ----------------------------------------------------------------------------------------------

struct Server::Impl {
  ServerOptions opt;
  asio::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  asio::signal_set signals{ioc, SIGINT, SIGTERM};
  std::string token;
  std::set<std::string> allowed_origins;
  std::map<std::string, StaticFile> static_files;
  std::unique_ptr<ExperimentStore> experiments;
  std::unique_ptr<SweepStore> sweeps;
  std::unique_ptr<RenderService> render;  // pictures: its own thread and OSMesa contexts

  // What a live snapshot shows, kept from the batches as they pass (I/O thread only): the latest
  // sample and a trail of positions at most kTrailSpacing_s apart, kTrailSeconds long.
  static constexpr double kTrailSpacing_s = 0.05, kTrailSeconds = 120.0;
  std::optional<engine::ControlSample> scene_latest;
  std::deque<std::pair<double, engine::Vec3>> scene_trail;  // (t, p_N)
  asio::thread_pool disk_pool{1};  // experiment requests: fsyncs and file reads
  std::unique_ptr<LiveSim> live;
  std::set<std::shared_ptr<WsSession>> clients;
  size_t connections = 0;
  std::map<asio::ip::address, size_t> connections_by_address;
  size_t unauthenticated_ws = 0;
  long session_counter = 0;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  double broadcast_us_max = 0.0, broadcast_us_sum = 0.0;  // fan-out cost on the I/O thread
  long broadcasts = 0;

  struct Route {
    http::verb method;
    std::string pattern;
    std::vector<std::string> parts;
    std::function<void(std::shared_ptr<HttpSessionBase>, const Request&,
                       std::map<std::string, std::string>&)>
        handler;
  };
  std::vector<Route> routes;

  explicit Impl(ServerOptions o);
  void accept();
  void add(http::verb m, std::string pattern, decltype(Route::handler) h);
  void register_routes();
  // Host and Origin: before anything else, for every request and upgrade.
  std::optional<ErrorBody> check_host_origin(const Request& req, bool websocket) const;
  // The token (bearer header or cookie) and the Content-Type of a REST request.
  std::optional<ErrorBody> check_request(const Request& req) const;
  // The request proves the token (header, cookie or ?token=), or none is needed.
  bool authenticated(const Request& req) const;
  void broadcast_batch(std::shared_ptr<const StateBatch> batch);
  void broadcast_event(const Json& event);
  Json hello(const std::string& session) const;
  void snapshot_when_ready(std::shared_ptr<HttpSessionBase> s, const Request& req,
                           render::CameraPreset camera, int w, int h, double trail_s, int tries_left);
  // The experiment's cached report page, streamed from disk, if there is one.
  std::optional<http::response<http::file_body>> cached_report(const std::string& id, unsigned version,
                                                               bool keep_alive) const;
  // Runs `work` on the render thread and sends its response from the session's executor.
  void render_then_send(std::shared_ptr<HttpSessionBase> s, unsigned version, bool keep,
                        std::function<http::message_generator(RenderService::Context&, unsigned, bool)> work);
};

namespace {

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
      const double max_rate = srv_.live->stream_rate_hz();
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

    // API routes
    std::vector<std::string> parts;
    {
      std::stringstream ss(path);
      for (std::string p; std::getline(ss, p, '/');)
        if (!p.empty()) parts.push_back(p);
    }
    std::string allow;
    for (auto& r : srv_.routes) {
      if (r.parts.size() != parts.size()) continue;
      std::map<std::string, std::string> params;
      bool match = true;
      for (size_t i = 0; i < parts.size() && match; ++i) {
        if (r.parts[i].front() == '{') params[r.parts[i].substr(1, r.parts[i].size() - 2)] = parts[i];
        else match = r.parts[i] == parts[i];
      }
      if (!match) continue;
      if (r.method != req.method()) {
        allow += (allow.empty() ? "" : ", ") + std::string(http::to_string(r.method));
        continue;
      }
      return r.handler(shared_from_this(), req, params);
    }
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

// Parses a JSON body (empty means null: no body); answers 400 itself and returns nullopt on
// failure. A literal `null` is not "no body": every body this server reads is an object.
std::optional<Json> body_of(const std::shared_ptr<HttpSessionBase>& s, const Request& req) {
  if (req.body().empty()) return Json(nullptr);
  try {
    Json j = io::parse_json(req.body());
    if (j.is_null()) {
      s->send(json_response(http::status::bad_request,
                            error_json("malformed", "the body is null; valid: a JSON object, or no body where none is needed", ""),
                            req.version(), req.keep_alive()));
      return std::nullopt;
    }
    return j;
  } catch (const io::JsonTextError& e) {
    // A numeral beyond double's range is valid JSON text with a non-finite value: 422, as for
    // any value out of range. Anything else is not a body this server reads: 400.
    const bool not_finite = e.kind() == io::JsonTextError::Kind::kNotFinite;
    s->send(json_response(not_finite ? http::status::unprocessable_entity : http::status::bad_request,
                          error_json(not_finite ? "invalid" : "malformed",
                                     std::string(not_finite ? "" : "the body is not JSON this server reads: ") +
                                         e.what(),
                                     ""),
                          req.version(), req.keep_alive()));
    return std::nullopt;
  }
}

}  // namespace

// ----------------------------------------------------------------------------------------------

Server::Impl::Impl(ServerOptions o) : opt(std::move(o)) {
  boost::system::error_code ec;
  const auto addr = asio::ip::make_address(opt.host, ec);
  if (ec) throw std::runtime_error("--host " + opt.host + " is not an IP address");
  const tcp::endpoint ep(addr, opt.port);
  acceptor.open(ep.protocol());
  acceptor.set_option(asio::socket_base::reuse_address(true));
  acceptor.bind(ep, ec);
  if (ec) throw std::runtime_error("cannot listen on " + opt.host + ":" + std::to_string(opt.port) + ": " + ec.message());
  acceptor.listen(asio::socket_base::max_listen_connections);
  const unsigned short port = acceptor.local_endpoint().port();

  std::filesystem::create_directories(opt.data_dir);
  if (!addr.is_loopback()) {
    // Off loopback a token guards everything: 24 random bytes, shown once, kept 0600.
    token = random_hex(24);
    const auto file = opt.data_dir / "token";
    // Created 0600 from the start: the token is never readable by others, even briefly.
    write_file_atomic(file, token + "\n",
                      std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    std::printf("auvtune: access token (also in %s): %s\n", file.c_str(), token.c_str());
  }
  for (const char* h : {"127.0.0.1", "localhost", "[::1]"})
    allowed_origins.insert("http://" + std::string(h) + ":" + std::to_string(port));
  if (!addr.is_loopback() && !addr.is_unspecified())
    allowed_origins.insert("http://" + opt.host + ":" + std::to_string(port));
  for (const auto& a : opt.allow_origins) allowed_origins.insert(a);
  if (!addr.is_loopback() && !addr.is_unspecified()) opt.allow_hosts.push_back(opt.host);
  static_files = load_static(opt.web_dir);

  experiments = std::make_unique<ExperimentStore>(opt.data_dir, opt.config_dir, opt.workers, opt.experiment_limits);
  auto to_clients = [this](const Json& e) {
    Json ev = e;
    ev["type"] = "event";
    asio::post(ioc, [this, ev] { broadcast_event(ev); });
  };
  experiments->set_listener(to_clients);
  sweeps = std::make_unique<SweepStore>(opt.data_dir, opt.config_dir, opt.workers);
  sweeps->set_listener(to_clients);
  render = std::make_unique<RenderService>();
  engine::Config cfg = io::load_config({opt.config_dir, opt.scenario, {}});
  live = std::make_unique<LiveSim>(
      cfg, opt.config_dir, opt.stream_rate_hz,
      LiveSim::Hooks{[this](std::shared_ptr<const StateBatch> b) {
                       asio::post(ioc, [this, b = std::move(b)] { broadcast_batch(b); });
                     },
                     [this](Json e) {
                       asio::post(ioc, [this, e = std::move(e)] { broadcast_event(e); });
                     }},
      opt.max_schedule_rows);
  register_routes();
}

void Server::Impl::broadcast_batch(std::shared_ptr<const StateBatch> batch) {
  const auto t0 = std::chrono::steady_clock::now();
  // The snapshot's trail: a point every kTrailSpacing_s; only the last sample is kept whole.
  if (!batch->samples.empty()) {
    if (scene_latest && batch->samples.front().t_s < scene_latest->t_s) scene_trail.clear();  // a reset
    for (const auto& smp : batch->samples)
      if (scene_trail.empty() || smp.t_s - scene_trail.back().first >= kTrailSpacing_s)
        scene_trail.emplace_back(smp.t_s, smp.x.p_N_m);
    scene_latest = batch->samples.back();
    while (scene_latest->t_s - scene_trail.front().first > kTrailSeconds) scene_trail.pop_front();
  }
  std::map<int, std::shared_ptr<const std::string>> by_rate;  // serialise once per decimation
  for (const auto& c : std::vector<std::shared_ptr<WsSession>>(clients.begin(), clients.end())) {
    auto& text = by_rate[c->decimation()];
    if (!text) text = batch_text(*batch, c->decimation());
    c->send_state(text);
  }
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  broadcast_us_max = std::max(broadcast_us_max, us);
  broadcast_us_sum += us;
  ++broadcasts;
}

void Server::Impl::broadcast_event(const Json& event) {
  auto text = std::make_shared<const std::string>(dump(event));
  for (const auto& c : std::vector<std::shared_ptr<WsSession>>(clients.begin(), clients.end()))
    if (c->authed()) c->send_control(text);  // events name gains, ids and clients' addresses
}

Json status_json(const LiveStatus& st) {
  return {{"t", st.t_s}, {"running", st.running},
          {"speed", st.speed == 0.0 ? Json("max") : Json(st.speed)},
          {"fault", st.fault ? Json(*st.fault) : Json(nullptr)}};
}

Json Server::Impl::hello(const std::string& session) const {
  const Json cfg = live->config_json();
  return {{"type", "hello"},
          {"protocol", kProtocolVersion},
          {"session", session},
          {"capabilities", Json::array({"state", "events", "commands", "stream_rate", "experiments", "sweeps", "pictures"})},
          {"config", cfg},
          {"controller", cfg["controller"]},
          {"gains", {{"pid", cfg["controllers"]["pid"]}, {"adaptive", cfg["controllers"]["adaptive"]}}},
          {"schedule", cfg["live"]},
          {"stream_rate_hz", live->stream_rate_hz()},
          {"scenarios", live->scenario_names()},
          {"state", live->state_json()},
          {"status", status_json(live->status())}};
}

std::optional<ErrorBody> Server::Impl::check_host_origin(const Request& req, bool ws) const {
  // Two Host headers: two parties could each read a different one.
  if (req.count(http::field::host) > 1) {
    return ErrorBody{http::status::bad_request, "bad_host", "the request has more than one Host header; valid: one",
                     "Host"};
  }
  const std::string host = host_of(req[http::field::host]);
  const bool host_ok = is_loopback_host(host) ||
                       std::find(opt.allow_hosts.begin(), opt.allow_hosts.end(), host) != opt.allow_hosts.end();
  if (!host_ok) {
    return ErrorBody{http::status::bad_request, "bad_host",
                     "Host " + std::string(req[http::field::host]) +
                         " is not this server; valid: a loopback name or address, or one given with --allow-host",
                     "Host"};
  }
  const bool changes_state = ws || req.method() == http::verb::put || req.method() == http::verb::post ||
                             req.method() == http::verb::delete_ || req.method() == http::verb::patch;
  const auto origin = req.find(http::field::origin);
  if (changes_state && origin != req.end() && !allowed_origins.count(std::string(origin->value()))) {
    return ErrorBody{http::status::forbidden, "bad_origin",
                     "Origin " + std::string(origin->value()) + " may not change this server", "Origin"};
  }
  return std::nullopt;
}

bool Server::Impl::authenticated(const Request& req) const {
  if (token.empty()) return true;
  const std::string auth(req[http::field::authorization]);
  if (auth.rfind("Bearer ", 0) == 0 && constant_time_equal(auth.substr(7), token)) return true;
  if (const auto c = cookie_value(req, kTokenCookie); c && constant_time_equal(*c, token)) return true;
  const auto q = query_param(std::string(req.target()), "token");
  return q && constant_time_equal(*q, token);
}

std::optional<ErrorBody> Server::Impl::check_request(const Request& req) const {
  if (!token.empty()) {
    const std::string auth(req[http::field::authorization]);
    const bool bearer = auth.rfind("Bearer ", 0) == 0 && constant_time_equal(auth.substr(7), token);
    // The cookie is set by a page load with ?token= (see token_redirect); SameSite=Strict keeps
    // other sites' pages from sending it, and the Origin check above stands as well.
    const auto c = cookie_value(req, kTokenCookie);
    if (!bearer && !(c && constant_time_equal(*c, token))) {
      return ErrorBody{http::status::unauthorized, "unauthorized",
                       "this server needs Authorization: Bearer TOKEN (printed at start-up), or open "
                       "/?token=TOKEN once in a browser",
                       "Authorization"};
    }
  }
  if (req.method() == http::verb::put || req.method() == http::verb::post) {
    const std::string ct(req[http::field::content_type]);
    const std::string media = ct.substr(0, ct.find(';'));
    if (media != "application/json") {
      return ErrorBody{http::status::unsupported_media_type, "unsupported_media_type",
                       "Content-Type " + (ct.empty() ? std::string("(none)") : ct) +
                           " is not accepted; valid: application/json",
                       "Content-Type"};
    }
  }
  return std::nullopt;
}

ConnectionSlot::ConnectionSlot(Server::Impl& s, asio::ip::address a) : srv(s), address(std::move(a)) {
  ++srv.connections;
  ++srv.connections_by_address[address];
}

ConnectionSlot::~ConnectionSlot() {
  --srv.connections;
  if (auto it = srv.connections_by_address.find(address); it != srv.connections_by_address.end() && --it->second == 0)
    srv.connections_by_address.erase(it);
}

void Server::Impl::add(http::verb m, std::string pattern, decltype(Route::handler) h) {
  Route r{m, pattern, {}, std::move(h)};
  std::stringstream ss(pattern);
  for (std::string p; std::getline(ss, p, '/');)
    if (!p.empty()) r.parts.push_back(p);
  routes.push_back(std::move(r));
}

void Server::Impl::register_routes() {
  using P = std::map<std::string, std::string>;
  using S = std::shared_ptr<HttpSessionBase>;
  auto ok = [](const S& s, const Request& req, const Json& j, http::status st = http::status::ok) {
    s->send(json_response(st, j, req.version(), req.keep_alive()));
  };
  auto err = [](const S& s, const Request& req, http::status st, const std::string& code,
                const std::string& msg, const std::string& field = "") {
    s->send(json_response(st, error_json(code, msg, field), req.version(), req.keep_alive()));
  };
  // A command for the simulation thread; the answer comes back on the I/O thread.
  auto command = [this](const S& s, const Request& req, std::string type, Json body) {
    const unsigned version = req.version();
    const bool keep = req.keep_alive();
    auto ex = s->executor();
    live->post({std::move(type), std::move(body), s->who(), [s, ex, version, keep](CommandResult r) {
                  asio::post(ex, [s, r = std::move(r), version, keep] {
                    if (r.ok) {
                      Json j = r.body;
                      j["ok"] = true;
                      s->send(json_response(http::status::ok, j, version, keep));
                    } else {
                      s->send(json_response(static_cast<http::status>(r.error.status),
                                            error_json(r.error.code, r.error.message, r.error.field),
                                            version, keep));
                    }
                  });
                }});
  };
  auto with_body = [command](std::string type) {
    return [command, type](S s, const Request& req, P&) {
      if (auto b = body_of(s, req)) command(s, req, type, *b);
    };
  };

  add(http::verb::get, "/api/health", [this, ok](S s, const Request& req, P&) {
    const LiveStatus st = live->status();
    ok(s, req, {{"status", "ok"}, {"protocol", kProtocolVersion}, {"version", "0.1.0"},
                {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()},
                {"clients", clients.size()},
                {"sim", {{"t", st.t_s}, {"running", st.running},
                         {"speed", st.speed == 0.0 ? Json("max") : Json(st.speed)},
                         {"fault", st.fault ? Json(*st.fault) : Json(nullptr)},
                         {"missed_deadlines", st.missed_deadlines}, {"max_lag_s", st.max_lag_s},
                         {"steps", st.steps}}},
                {"publish", {{"handoff_us_max", st.handoff_us_max}, {"handoff_us_mean", st.handoff_us_mean},
                             {"broadcast_us_max", broadcast_us_max},
                             {"broadcast_us_mean", broadcasts ? broadcast_us_sum / broadcasts : 0.0},
                             {"batches", broadcasts}}}});
  });
  add(http::verb::get, "/api/config", [this, ok](S s, const Request& req, P&) { ok(s, req, live->config_json()); });
  add(http::verb::get, "/api/state", [this, ok](S s, const Request& req, P&) {
    Json j = live->state_json();
    j["status"] = status_json(live->status());
    ok(s, req, j);
  });
  add(http::verb::get, "/api/openapi.json", [ok](S s, const Request& req, P&) { ok(s, req, Json::parse(openapi_document())); });
  add(http::verb::put, "/api/controller", with_body("set_controller"));
  add(http::verb::put, "/api/gains/{controller}", [command, err](S s, const Request& req, P& p) {
    auto b = body_of(s, req);
    if (!b) return;
    const std::string c = p["controller"];
    if (c != "pid" && c != "adaptive")
      return err(s, req, http::status::not_found, "not_found", "no controller " + c + "; valid: pid, adaptive",
                 "controller");
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed", "the body must be an object {\"gains\": {...}}");
    Json body = *b;
    // Accept the gains object itself as well as {"gains": {...}}; the controller is the path's.
    if (!body.contains("gains")) body = Json{{"gains", body}};
    for (const auto& [key, value] : body.items())
      if (key != "gains")
        return err(s, req, http::status::unprocessable_entity, "invalid",
                   "unknown key " + key + "; valid keys: gains (the controller is in the path)", key);
    body["controller"] = c;
    command(s, req, "set_gains", body);
  });
  add(http::verb::put, "/api/setpoint", [command, err](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    // An empty body would replace the schedule with a hold of the current row: say so instead.
    if (b->is_null())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body is empty; valid: an object {\"phi_deg\", \"theta_deg\", \"psi_deg\", \"u\"} (each optional)");
    command(s, req, "set_setpoint", *b);
  });
  add(http::verb::put, "/api/schedule", with_body("set_schedule"));
  add(http::verb::post, "/api/sim/pause", with_body("pause"));
  add(http::verb::post, "/api/sim/resume", with_body("resume"));
  add(http::verb::post, "/api/sim/step", with_body("step"));
  add(http::verb::post, "/api/sim/reset", with_body("reset"));
  add(http::verb::put, "/api/sim/speed", with_body("set_speed"));

  // Experiments touch the disk (fsyncs, result files): that work runs on the disk thread, so
  // the I/O thread that streams the live simulation never waits for it.
  auto on_disk = [this](S s, const Request& req, std::function<http::message_generator(unsigned, bool)> work) {
    const unsigned version = req.version();
    const bool keep = req.keep_alive();
    asio::post(disk_pool, [s, work = std::move(work), version, keep] {
      std::optional<http::message_generator> res;
      try {
        res.emplace(work(version, keep));
      } catch (const std::exception& e) {
        res.emplace(failure_response(e, version, keep));
      }
      asio::post(s->executor(), [s, res = std::move(res)]() mutable { s->send(std::move(*res)); });
    });
  };
  auto not_found = [](const std::string& id, unsigned v, bool k) {
    return json_response(http::status::not_found, error_json("not_found", "no experiment " + id, "id"), v, k);
  };
  // A CSV file of a stored result; it can vanish under a concurrent delete, hence the open check.
  auto csv_or_404 = [](const std::optional<std::filesystem::path>& path, const std::string& missing,
                       unsigned v, bool k) -> http::message_generator {
    if (path) {
      if (auto res = file_response(*path, "text/csv; charset=utf-8", v, k)) return std::move(*res);
    }
    return json_response(http::status::not_found, error_json("not_found", missing, "id"), v, k);
  };
  auto invalid = [](const engine::ConfigError& e, unsigned v, bool k) {
    std::string msg = e.what();
    if (msg.rfind("config error: ", 0) == 0) msg = msg.substr(14);
    return json_response(http::status::unprocessable_entity, error_json("invalid", msg, e.field()), v, k);
  };

  add(http::verb::post, "/api/experiments", [this, err, on_disk, invalid](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body must be an object {\"scenario\", \"controller\", \"overrides\", \"timeseries_rate_hz\"}");
    on_disk(s, req, [this, body = *b, invalid](unsigned v, bool k) {
      try {
        const std::string id = experiments->submit(body);
        return json_response(http::status::accepted, {{"id", id}, {"status", "queued"}}, v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
    });
  });
  add(http::verb::get, "/api/experiments", [this, on_disk](S s, const Request& req, P&) {
    on_disk(s, req, [this](unsigned v, bool k) { return json_response(http::status::ok, experiments->list(), v, k); });
  });
  add(http::verb::get, "/api/experiments/{id}", [this, on_disk, not_found](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], not_found](unsigned v, bool k) {
      if (auto j = experiments->get(id)) return json_response(http::status::ok, *j, v, k);
      return not_found(id, v, k);
    });
  });
  add(http::verb::get, "/api/experiments/{id}/timeseries.csv", [this, on_disk, csv_or_404](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], csv_or_404](unsigned v, bool k) {
      return csv_or_404(experiments->timeseries_path(id), "no time series for experiment " + id, v, k);
    });
  });
  add(http::verb::delete_, "/api/experiments/{id}", [this, on_disk, not_found](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], not_found](unsigned v, bool k) {
      switch (experiments->remove(id)) {
        case ExperimentStore::RemoveResult::kRemoved:
          return json_response(http::status::ok, {{"ok", true}, {"id", id}}, v, k);
        case ExperimentStore::RemoveResult::kNotFound:
          break;
      }
      return not_found(id, v, k);
    });
  });
  add(http::verb::post, "/api/experiments/{id}/cancel", [this, on_disk, not_found](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], not_found](unsigned v, bool k) {
      switch (experiments->cancel(id)) {
        case ExperimentStore::CancelResult::kCancelled:
          return json_response(http::status::ok, {{"id", id}, {"status", "cancelled"}}, v, k);
        case ExperimentStore::CancelResult::kCancelling:
          return json_response(http::status::accepted, {{"id", id}, {"status", "cancelling"}}, v, k);
        case ExperimentStore::CancelResult::kFinal:
          return json_response(http::status::conflict,
                               error_json("conflict", "experiment " + id + " has already ended", "id"), v, k);
        case ExperimentStore::CancelResult::kNotFound:
          break;
      }
      return not_found(id, v, k);
    });
  });

  // Sweeps (issue 6): validated on the disk thread (the spec reads config files), run on the
  // sweep store's own thread pool; progress goes to every client as "sweep" events.
  auto no_sweep = [](const std::string& id, unsigned v, bool k) {
    return json_response(http::status::not_found, error_json("not_found", "no sweep " + id, "id"), v, k);
  };
  add(http::verb::post, "/api/sweeps", [this, err, on_disk, invalid](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    if (!b->is_object())
      return err(s, req, http::status::bad_request, "malformed", "the body must be an object {\"spec\": {...}, \"force\": false}");
    on_disk(s, req, [this, body = *b, invalid](unsigned v, bool k) {
      try {
        return json_response(http::status::accepted, sweeps->submit(body), v, k);
      } catch (const engine::ConfigError& e) {
        return invalid(e, v, k);
      }
    });
  });
  add(http::verb::get, "/api/sweeps", [this, on_disk](S s, const Request& req, P&) {
    on_disk(s, req, [this](unsigned v, bool k) { return json_response(http::status::ok, sweeps->list(), v, k); });
  });
  add(http::verb::get, "/api/sweeps/{id}", [this, on_disk, no_sweep](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], no_sweep](unsigned v, bool k) {
      if (auto j = sweeps->get(id)) return json_response(http::status::ok, *j, v, k);
      return no_sweep(id, v, k);
    });
  });
  add(http::verb::post, "/api/sweeps/{id}/cancel", [this, on_disk, no_sweep](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], no_sweep](unsigned v, bool k) {
      switch (sweeps->cancel(id)) {
        case SweepStore::CancelResult::kCancelled:
          return json_response(http::status::ok, {{"id", id}, {"status", "cancelled"}}, v, k);
        case SweepStore::CancelResult::kCancelling:
          return json_response(http::status::accepted, {{"id", id}, {"status", "cancelling"}}, v, k);
        case SweepStore::CancelResult::kFinal:
          return json_response(http::status::conflict,
                               error_json("conflict", "sweep " + id + " has already ended", "id"), v, k);
        case SweepStore::CancelResult::kNotFound:
          break;
      }
      return no_sweep(id, v, k);
    });
  });
  add(http::verb::get, "/api/sweeps/{id}/summary.csv", [this, on_disk, csv_or_404](S s, const Request& req, P& p) {
    on_disk(s, req, [this, id = p["id"], csv_or_404](unsigned v, bool k) {
      return csv_or_404(sweeps->summary_csv_path(id), "no summary for sweep " + id + " (unknown, or not done)", v, k);
    });
  });

  // Pictures (issue 5) run on the render thread (render_then_send); a full queue answers 503.
  add(http::verb::post, "/api/snapshot", [this, err](S s, const Request& req, P&) {
    auto b = body_of(s, req);
    if (!b) return;
    Json body = b->is_null() ? Json::object() : *b;
    if (!body.is_object())
      return err(s, req, http::status::bad_request, "malformed",
                 "the body must be an object {\"camera\", \"size\", \"trail_s\"} (all optional)");
    render::CameraPreset camera = render::CameraPreset::kIso;
    int w = 1280, h = 720;
    double trail_s = kTrailSeconds;
    for (const auto& [k, v] : body.items()) {
      if (k == "camera") {
        const auto c = v.is_string() ? render::parse_camera(v.get<std::string>()) : std::nullopt;
        if (!c)
          return err(s, req, http::status::unprocessable_entity, "invalid",
                     "camera = " + v.dump() + " is not a camera; valid: iso, side, top, chase", "camera");
        camera = *c;
      } else if (k == "size") {
        try {
          if (!v.is_string()) throw std::invalid_argument("size = " + v.dump() + " is not a string \"WxH\"");
          std::tie(w, h) = render::parse_size("size", v.get<std::string>());
        } catch (const std::invalid_argument& e) {
          return err(s, req, http::status::unprocessable_entity, "invalid",
                     std::string(e.what()) + " (each side 1 to " + std::to_string(render::kMaxImageSidePx) + ")",
                     "size");
        }
      } else if (k == "trail_s") {
        if (!v.is_number() || !(v.get<double>() >= 0.0) || v.get<double>() > kTrailSeconds)
          return err(s, req, http::status::unprocessable_entity, "invalid",
                     "trail_s = " + v.dump() + " is out of range; valid: [0, " + std::to_string(int(kTrailSeconds)) + "] s",
                     "trail_s");
        trail_s = v.get<double>();
      } else {
        return err(s, req, http::status::unprocessable_entity, "invalid",
                   "unknown key " + k + "; valid keys: camera, size, trail_s", k);
      }
    }
    snapshot_when_ready(s, req, camera, w, h, trail_s, 10);
  });
  // A report is rendered once, on the render thread, and cached beside the experiment
  // (report.html); later requests stream that file. The render thread is serial, so a second
  // request that queued behind the first finds the page the first one stored.
  add(http::verb::get, "/api/experiments/{id}/report", [this](S s, const Request& req, P& p) {
    const std::string id = p["id"];
    if (auto cached = cached_report(id, req.version(), req.keep_alive())) return s->send(std::move(*cached));
    render_then_send(s, req.version(), req.keep_alive(),
                     [this, id](RenderService::Context&, unsigned v, bool k) -> http::message_generator {
      if (auto cached = cached_report(id, v, k)) return std::move(*cached);
      const auto j = experiments->get(id);
      if (!j)
        return json_response(http::status::not_found, error_json("not_found", "no experiment " + id, "id"), v, k);
      if ((*j)["metrics"].is_null() || (*j)["config"].is_null())
        return json_response(http::status::conflict,
                             error_json("conflict", "experiment " + id + " is " + (*j)["status"].get<std::string>() +
                                                        "; a report needs a finished run", "id"),
                             v, k);
      engine::Config cfg;
      try {
        cfg = io::config_from_json((*j)["config"]);
      } catch (const engine::ConfigError& e) {
        // Stored by an older engine whose config this one no longer reads.
        return json_response(http::status::conflict,
                             error_json("conflict",
                                        "experiment " + id + "'s stored config no longer reads in this engine: " +
                                            e.what(),
                                        "config." + e.field()),
                             v, k);
      }
      // The stored config run again: the engine is deterministic, so this is the stored run at
      // the full control rate; a difference from the stored metrics is reported, not hidden.
      // capture_run keeps bounded memory whatever the duration (figures decimated min/max).
      render::CapturedRun run = render::capture_run(cfg);
      render::Report rep = render::build_report({run});
      rep.title += " (experiment " + id + ")";
      if (io::to_json(run.metrics) != (*j)["metrics"])
        rep.notes.push_back("this engine's rerun gives metrics that differ from the stored ones "
                            "(the engine changed since the experiment ran); the report shows the rerun");
      std::string html = render::report_html(rep, true);
      try {
        experiments->store_report(id, html);
      } catch (const std::out_of_range&) {
        return json_response(http::status::not_found, error_json("not_found", "no experiment " + id, "id"), v, k);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "report of %s not cached: %s\n", id.c_str(), e.what());  // still answered
      }
      Response res = text_response(http::status::ok, std::move(html), "text/html; charset=utf-8", v, k);
      res.set("Content-Security-Policy", kReportCsp);
      return res;
    });
  });
}


// The live frame is copied here, on the I/O thread that owns the trail, and rendered on the
// render thread. Right after start-up there may be no batch yet: wait for one, 20 ms at a time.
void Server::Impl::snapshot_when_ready(std::shared_ptr<HttpSessionBase> s, const Request& req,
                                       render::CameraPreset camera, int w, int h, double trail_s,
                                       int tries_left) {
  if (!scene_latest) {
    if (tries_left <= 0) {
      s->send(json_response(http::status::service_unavailable,
                            error_json("busy", "no simulation sample yet; retry in a moment", ""),
                            req.version(), req.keep_alive()));
      return;
    }
    auto timer = std::make_shared<asio::steady_timer>(ioc, std::chrono::milliseconds(20));
    timer->async_wait([this, s, req, camera, w, h, trail_s, tries_left, timer](beast::error_code) {
      snapshot_when_ready(s, req, camera, w, h, trail_s, tries_left - 1);
    });
    return;
  }
  render::SceneFrame frame;
  frame.q_NB = scene_latest->x.q_NB;
  frame.p_N_m = scene_latest->x.p_N_m;
  frame.q_NB_desired = scene_latest->setpoint.attitude.q_ND;
  frame.t_s = scene_latest->t_s;
  for (const auto& [t, p] : scene_trail)
    if (scene_latest->t_s - t <= trail_s) frame.trail_N_m.push_back(p);
  frame.trail_N_m.push_back(frame.p_N_m);
  // The batches carry the contact flag, not the points: the marker goes at the vehicle.
  if (scene_latest->contact) frame.contacts_N_m.push_back(frame.p_N_m);
  Json cfg_doc = live->config_json();
  cfg_doc.erase("live");  // the running schedule, not part of a Config
  render_then_send(s, req.version(), req.keep_alive(),
                   [frame, camera, w, h, cfg_doc](RenderService::Context& ctx, unsigned v, bool k) {
    const engine::Config cfg = io::config_from_json(cfg_doc);
    render::SceneSetup setup;
    setup.tank = cfg.tank;
    setup.vehicle = cfg.vehicle;
    const auto png = render::encode_png(ctx.renderer(setup, w, h).render(frame, camera));
    Response res = text_response(http::status::ok, std::string(png.begin(), png.end()), "image/png", v, k);
    char t[32];
    std::snprintf(t, sizeof t, "%.6f", frame.t_s);
    res.set("X-Auvtune-Sim-Time", t);
    return res;
  });
}

std::optional<http::response<http::file_body>> Server::Impl::cached_report(const std::string& id,
                                                                           unsigned version,
                                                                           bool keep_alive) const {
  const auto path = experiments->report_path(id);
  if (!path) return std::nullopt;
  auto res = file_response(*path, "text/html; charset=utf-8", version, keep_alive);
  if (res) res->set("Content-Security-Policy", kReportCsp);
  return res;
}

void Server::Impl::render_then_send(std::shared_ptr<HttpSessionBase> s, unsigned version, bool keep,
                                    std::function<http::message_generator(RenderService::Context&, unsigned, bool)> work) {
  const bool queued = render->post([s, work = std::move(work), version, keep](RenderService::Context& ctx) {
    std::optional<http::message_generator> res;
    try {
      res.emplace(work(ctx, version, keep));
    } catch (const std::exception& e) {
      res.emplace(failure_response(e, version, keep));
    }
    asio::post(s->executor(), [s, res = std::move(res)]() mutable { s->send(std::move(*res)); });
  });
  if (!queued)
    s->send(json_response(http::status::service_unavailable,
                          error_json("busy", "the renderer has " + std::to_string(RenderService::kMaxQueued) +
                                                 " pictures queued; retry later", ""),
                          version, keep));
}

namespace {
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
}  // namespace

void Server::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec != asio::error::operation_aborted) accept();
      return;
    }
    beast::error_code ep_ec;
    const auto address = socket.remote_endpoint(ep_ec).address();
    const auto by_address = connections_by_address.find(address);
    const size_t from_address = by_address == connections_by_address.end() ? 0 : by_address->second;
    if (connections >= opt.max_connections) {
      refuse_busy(std::move(socket), "too many connections; retry later");
    } else if (from_address >= opt.max_connections_per_address) {
      refuse_busy(std::move(socket), "too many connections from " + address.to_string() + " (at most " +
                                         std::to_string(opt.max_connections_per_address) + "); retry later");
    } else {
      // The last reserved_auth_connections slots: only for a request that proves the token.
      const bool reserved_only =
          !token.empty() && connections + opt.reserved_auth_connections >= opt.max_connections;
      std::make_shared<HttpSession>(std::move(socket), *this, std::make_shared<ConnectionSlot>(*this, address),
                                    reserved_only)
          ->start();
    }
    accept();
  });
}

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Server::~Server() {
  stop();
  if (impl_->live) impl_->live->stop();
}

void Server::run() {
  impl_->signals.async_wait([this](beast::error_code, int) { stop(); });
  impl_->accept();
  impl_->live->start();
  impl_->ioc.run();
  impl_->live->stop();
}

void Server::stop() {
  asio::post(impl_->ioc, [impl = impl_.get()] {
    beast::error_code ignored;
    impl->acceptor.close(ignored);
    impl->ioc.stop();
  });
}

unsigned short Server::port() const { return impl_->acceptor.local_endpoint().port(); }
const std::string& Server::token() const { return impl_->token; }

std::vector<RouteInfo> Server::routes() const {
  std::vector<RouteInfo> out;
  for (const auto& r : impl_->routes) out.push_back({std::string(http::to_string(r.method)), r.pattern});
  return out;
}

}  // namespace auvtune::server
