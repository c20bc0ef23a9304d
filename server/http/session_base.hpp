// What a route handler answers through: one HTTP connection's send, its executor, and who it is
// ("rest:ADDR:PORT", the `by` of events).
#pragma once

#include <memory>
#include <string>

#include "http/beast.hpp"

namespace auvtune::server {

// The HTTP side of a connection; a WebSocket upgrade hands the socket over.
class HttpSessionBase : public std::enable_shared_from_this<HttpSessionBase> {
 public:
  virtual ~HttpSessionBase() = default;
  // Any response: a string body, or a file streamed from disk (http::file_body).
  virtual void send(http::message_generator res) = 0;
  virtual std::string who() const = 0;
  virtual asio::any_io_executor executor() = 0;
};

}  // namespace auvtune::server
