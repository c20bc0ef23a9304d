// The Foxglove WebSocket protocol v1 (subprotocol foxglove.websocket.v1, the spec of the
// foxglove-sdk / ws-protocol repositories): the messages this server sends and the binary frames
// it reads, with no sockets. PROTOCOL.md "Foxglove WebSocket" says what goes over /foxglove.
//
// Binary frames start with a one-byte opcode; every integer is little-endian:
//   server: 0x01 Message Data   u32 subscription id, u64 time (ns), payload
//           0x02 Time           u64 time (ns)
//           0x03 Service Call Response  u32 service id, u32 call id, u32 encoding length,
//                                        encoding, payload
//   client: 0x02 Service Call Request   the same layout as the response
// The times are the simulated time in ns (io::foxglove::time_ns), as in the MCAP recordings.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/config_json.hpp"
#include "io/foxglove/channels.hpp"

namespace auvtune::server::foxglove {

using io::Json;
using Channel = io::foxglove::Channel;

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";
inline constexpr std::uint8_t kOpMessageData = 0x01, kOpTime = 0x02, kOpServiceCallResponse = 0x03;
inline constexpr std::uint8_t kClientOpMessageData = 0x01, kClientOpServiceCallRequest = 0x02;
inline constexpr std::size_t kMessageDataHeader = 13;  // opcode, u32, u64

// Status levels.
inline constexpr int kInfo = 0, kWarning = 1, kError = 2;

// A channel's id on the wire: its io::foxglove::Channel + 1 (fixed, so a reconnecting client
// finds the same ids with the same topic, encoding and schema).
std::uint32_t channel_id(Channel c);
std::optional<Channel> channel_of_id(std::uint64_t id);

// The per-sample channels whose rate can be set (the others go out as they happen: metrics at a
// segment's end, events, the scene on subscribing and after a reset), and their defaults.
inline constexpr double kDefaultRate_hz = 100.0, kMinRate_hz = 0.1, kMaxRate_hz = 1000.0;
bool rate_settable(Channel c);
// "TOPIC=HZ" (--foxglove-rate) into the map; throws std::invalid_argument naming the topic or
// the rate and what is valid.
void parse_rate(const std::string& spec, std::map<Channel, double>& rates);

std::array<char, kMessageDataHeader> message_data_header(std::uint32_t subscription,
                                                         std::uint64_t t_ns);
std::string time_frame(std::uint64_t t_ns);
std::string service_call_response(std::uint32_t service, std::uint32_t call,
                                  std::string_view encoding, std::string_view payload);

struct ServiceCallRequest {
  std::uint32_t service = 0, call = 0;
  std::string encoding;
  std::string_view payload;  // into the frame
};
// A client's binary frame as a service call (opcode 0x02); an error text otherwise.
std::optional<ServiceCallRequest> parse_service_call(std::string_view frame, std::string& error);

// The services (PROTOCOL.md): the live commands pause, resume, step, reset, set_controller, and
// snapshot (a PNG of the live scene). JSON requests and responses with jsonschema schemas.
enum class Service : std::uint32_t {
  kPause = 1,
  kResume,
  kStep,
  kReset,
  kSetController,
  kSnapshot
};
inline constexpr std::uint32_t kServiceCount = 6;
std::optional<Service> service_of_id(std::uint32_t id);
const char* service_name(Service s);

Json server_info(const std::string& session_id);
Json advertise();
Json advertise_services();
Json status(int level, const std::string& message);
// RFC 4648 base64 (the snapshot service's PNG).
std::string base64(std::string_view bytes);

// {"op": "parameterValues", "parameters": [...], "id"?}
Json parameter_values(Json parameters, const std::optional<std::string>& id);

}  // namespace auvtune::server::foxglove
