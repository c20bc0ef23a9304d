// One HTTP connection: the raw header looked at before Beast parses it (obs-fold refused), one
// deadline for a request, the checks in order (Host, Origin, token, Content-Type, then the body),
// the router, static files, and the hand-over of an upgrade to a WebSocket.
#pragma once

#include <memory>
#include <string>

#include "server_impl.hpp"

namespace auvtune::server {

void start_http_session(tcp::socket socket, Server::Impl& srv, std::shared_ptr<ConnectionSlot> slot,
                        bool reserved_only);

// Over a connection limit: a complete 503, then a graceful close (what the client sent is
// drained, so the close is not a reset that loses the answer).
void refuse_busy(tcp::socket socket, const std::string& message);

}  // namespace auvtune::server
