// The Boost.Beast names and the limits every part of the HTTP layer shares (issue 10 "Limits").
#pragma once

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstddef>

#include "io/config_json.hpp"

namespace auvtune::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Json = io::Json;
using Request = http::request<http::string_body>;
using Response = http::response<http::string_body>;

inline constexpr int kProtocolVersion = 1;
inline constexpr size_t kBodyLimit = 1 << 20;          // 1 MiB
inline constexpr size_t kHeaderLimit = 16 << 10;       // 16 KiB
inline constexpr size_t kWsMessageLimit = 64 << 10;    // 64 KiB
inline constexpr size_t kMaxQueuedStateBatches = 32;   // ~0.6 s of batches per client
inline constexpr size_t kMaxQueuedControl = 1024;      // acks and events a client may owe
inline constexpr auto kWriteTimeout = std::chrono::seconds(30);
inline constexpr const char* kTokenCookie = "auvtune_token";
inline constexpr const char* kCsp =
    "default-src 'self'; connect-src 'self'; img-src 'self' data:; style-src 'self'; "
    "script-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'";
// A report is a standalone page: inline styles and data: images, no scripts.
inline constexpr const char* kReportCsp = "default-src 'none'; img-src data:; style-src 'unsafe-inline'";

}  // namespace auvtune::server
