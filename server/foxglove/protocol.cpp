#include "foxglove/protocol.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "version.hpp"

namespace auvtune::server::foxglove {
namespace fg = io::foxglove;
namespace {

template <typename T>
void put_le(char* out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out[i] = static_cast<char>((v >> (8 * i)) & 0xff);
}

std::uint32_t get_u32_le(const char* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

struct ServiceSpec {
  Service id;
  const char* name;
  const char* type;
  Json request, response;  // JSON Schemas
};

Json number_field(const char* description) {
  return {{"type", "number"}, {"description", description}};
}

Json object_schema(const char* title, Json properties, Json required = Json::array()) {
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", title},
          {"type", "object"},
          {"properties", std::move(properties)},
          {"required", std::move(required)},
          {"additionalProperties", false}};
}

const std::vector<ServiceSpec>& specs() {
  static const std::vector<ServiceSpec> v = [] {
    const Json ok = {{"type", "boolean"}, {"description", "true: the command was applied"}};
    const Json t = number_field("simulated time after the command, s");
    auto ack = [&](const char* title) {
      return object_schema(title, {{"ok", ok}, {"t", t}}, {"ok", "t"});
    };
    std::vector<ServiceSpec> s;
    s.push_back({Service::kPause, "pause", "auvtune/Pause",
                 object_schema("auvtune.PauseRequest", Json::object()),
                 ack("auvtune.PauseResponse")});
    s.push_back({Service::kResume, "resume", "auvtune/Resume",
                 object_schema("auvtune.ResumeRequest", Json::object()),
                 ack("auvtune.ResumeResponse")});
    s.push_back(
        {Service::kStep, "step", "auvtune/Step",
         object_schema("auvtune.StepRequest", {{"steps",
                                                {{"type", "integer"},
                                                 {"minimum", 1},
                                                 {"maximum", 100000},
                                                 {"description",
                                                  "control steps to advance while paused (default "
                                                  "1), each 1/controllers.rate_hz s"}}}}),
         object_schema(
             "auvtune.StepResponse",
             {{"ok", ok},
              {"t", t},
              {"steps", {{"type", "integer"}, {"description", "control steps advanced"}}}},
             {"ok", "t", "steps"})});
    s.push_back(
        {Service::kReset, "reset", "auvtune/Reset",
         object_schema("auvtune.ResetRequest",
                       {{"scenario",
                         {{"type", "string"},
                          {"description",
                           "a scenario of the server's config folder (default: the running one)"}}},
                        {"end",
                         {{"type", "string"},
                          {"enum", {"hold", "pause", "loop"}},
                          {"description", "what the run does at the scenario's end"}}}}),
         object_schema(
             "auvtune.ResetResponse",
             {{"ok", ok},
              {"t", t},
              {"sessionId",
               {{"type", "string"}, {"description", "the serverInfo sessionId of the new run"}}}},
             {"ok", "t", "sessionId"})});
    s.push_back({Service::kSetController, "set_controller", "auvtune/SetController",
                 object_schema("auvtune.SetControllerRequest",
                               {{"controller",
                                 {{"type", "string"},
                                  {"enum", {"pid", "adaptive"}},
                                  {"description", "the controller to run from now"}}}},
                               {"controller"}),
                 ack("auvtune.SetControllerResponse")});
    s.push_back(
        {Service::kSnapshot, "snapshot", "auvtune/Snapshot",
         object_schema(
             "auvtune.SnapshotRequest",
             {{"camera",
               {{"type", "string"},
                {"enum", {"iso", "side", "top", "chase"}},
                {"description", "camera preset (default iso)"}}},
              {"size",
               {{"type", "string"},
                {"description", "WxH in pixels, each side 1 to 4096 (default 1280x720)"}}},
              {"trail_s",
               number_field("seconds of path drawn behind the vehicle, 0 to 120 (default 120)")},
              {"output",
               {{"type", "string"},
                {"enum", {"base64", "path"}},
                {"description",
                 "base64: the PNG in the response (default); path: written under the server's data "
                 "folder"}}}}),
         object_schema(
             "auvtune.SnapshotResponse",
             {{"ok", ok},
              {"t", number_field("simulated time of the picture, s")},
              {"media_type", {{"type", "string"}, {"description", "image/png"}}},
              {"png_base64",
               {{"type", "string"}, {"description", "the PNG, base64 (output base64)"}}},
              {"path",
               {{"type", "string"}, {"description", "the PNG's file on the server (output path)"}}},
              {"bytes", {{"type", "integer"}, {"description", "the PNG's size, bytes"}}}},
             {"ok", "t", "media_type", "bytes"})});
    return s;
  }();
  return v;
}

}  // namespace

std::uint32_t channel_id(Channel c) { return static_cast<std::uint32_t>(c) + 1; }

std::optional<Channel> channel_of_id(std::uint64_t id) {
  if (id < 1 || id > static_cast<std::uint64_t>(fg::kChannelCount)) return std::nullopt;
  return static_cast<Channel>(id - 1);
}

bool rate_settable(Channel c) {
  return c == Channel::kState || c == Channel::kSetpoint || c == Channel::kThetaHat ||
         c == Channel::kThrusters || c == Channel::kTf;
}

void parse_rate(const std::string& spec, std::map<Channel, double>& rates) {
  std::string valid;
  for (const auto& s : fg::channel_specs())
    if (rate_settable(s.id)) valid += (valid.empty() ? "" : ", ") + std::string(s.topic);
  const auto eq = spec.find('=');
  const std::string topic = spec.substr(0, eq);
  const fg::ChannelSpec* found = nullptr;
  for (const auto& s : fg::channel_specs())
    if (s.topic == topic && rate_settable(s.id)) found = &s;
  if (eq == std::string::npos || !found)
    throw std::invalid_argument("--foxglove-rate " + spec + ": " + topic +
                                " is not a topic with a rate; valid: TOPIC=HZ with TOPIC one of " +
                                valid);
  const std::string hz = spec.substr(eq + 1);
  char* end = nullptr;
  const double v = std::strtod(hz.c_str(), &end);
  if (hz.empty() || *end != '\0' || !(v >= kMinRate_hz && v <= kMaxRate_hz))
    throw std::invalid_argument("--foxglove-rate " + spec + ": the rate " + hz +
                                " is out of range; valid: 0.1 to 1000 Hz of simulated time");
  rates[found->id] = v;
}

std::array<char, kMessageDataHeader> message_data_header(std::uint32_t subscription,
                                                         std::uint64_t t_ns) {
  std::array<char, kMessageDataHeader> h{};
  h[0] = static_cast<char>(kOpMessageData);
  put_le(h.data() + 1, subscription);
  put_le(h.data() + 5, t_ns);
  return h;
}

std::string time_frame(std::uint64_t t_ns) {
  std::string f(9, '\0');
  f[0] = static_cast<char>(kOpTime);
  put_le(f.data() + 1, t_ns);
  return f;
}

std::string service_call_response(std::uint32_t service, std::uint32_t call,
                                  std::string_view encoding, std::string_view payload) {
  std::string f(13, '\0');
  f[0] = static_cast<char>(kOpServiceCallResponse);
  put_le(f.data() + 1, service);
  put_le(f.data() + 5, call);
  put_le(f.data() + 9, static_cast<std::uint32_t>(encoding.size()));
  f.append(encoding);
  f.append(payload);
  return f;
}

std::optional<ServiceCallRequest> parse_service_call(std::string_view frame, std::string& error) {
  if (frame.empty()) {
    error = "an empty binary message; valid: opcode 0x02 (service call request)";
    return std::nullopt;
  }
  const auto op = static_cast<std::uint8_t>(frame[0]);
  if (op == kClientOpMessageData) {
    error =
        "client publishing (binary opcode 0x01) is not supported: the server has no clientPublish "
        "capability";
    return std::nullopt;
  }
  if (op != kClientOpServiceCallRequest) {
    error =
        "binary opcode " + std::to_string(op) + " is not known; valid: 0x02 (service call request)";
    return std::nullopt;
  }
  if (frame.size() < 13) {
    error =
        "a service call request of " + std::to_string(frame.size()) +
        " bytes is too short; valid: at least 13 (opcode, service id, call id, encoding length)";
    return std::nullopt;
  }
  ServiceCallRequest r;
  r.service = get_u32_le(frame.data() + 1);
  r.call = get_u32_le(frame.data() + 5);
  const std::uint32_t n = get_u32_le(frame.data() + 9);
  if (n > frame.size() - 13) {
    error = "the service call's encoding length " + std::to_string(n) +
            " runs past the message's " + std::to_string(frame.size()) + " bytes";
    return std::nullopt;
  }
  r.encoding.assign(frame.substr(13, n));
  r.payload = frame.substr(13 + n);
  return r;
}

std::optional<Service> service_of_id(std::uint32_t id) {
  if (id < 1 || id > kServiceCount) return std::nullopt;
  return static_cast<Service>(id);
}

const char* service_name(Service s) {
  for (const auto& spec : specs())
    if (spec.id == s) return spec.name;
  return "";
}

Json server_info(const std::string& session_id) {
  return {{"op", "serverInfo"},
          {"name", std::string("auvtune ") + engine::engine_version()},
          {"capabilities", {"time", "parameters", "parametersSubscribe", "services"}},
          {"supportedEncodings", {"json"}},
          {"metadata", {{"engine_version", engine::engine_version()}, {"time", "simulated"}}},
          {"sessionId", session_id}};
}

Json advertise() {
  Json channels = Json::array();
  for (const auto& s : fg::channel_specs()) {
    channels.push_back({{"id", channel_id(s.id)},
                        {"topic", s.topic},
                        {"encoding", fg::kMessageEncoding},
                        {"schemaName", s.schema_name},
                        {"schema", fg::schema_text(s.id)},
                        {"schemaEncoding", fg::kSchemaEncoding}});
  }
  return {{"op", "advertise"}, {"channels", std::move(channels)}};
}

Json advertise_services() {
  Json services = Json::array();
  for (const auto& s : specs()) {
    auto schema = [](const Json& j) {
      return Json{{"encoding", "json"},
                  {"schemaName", j["title"]},
                  {"schemaEncoding", "jsonschema"},
                  {"schema", j.dump()}};
    };
    // The `request` / `response` objects of the current spec, and the older requestSchema /
    // responseSchema strings (the schema text) for clients that predate them.
    services.push_back({{"id", static_cast<std::uint32_t>(s.id)},
                        {"name", s.name},
                        {"type", s.type},
                        {"request", schema(s.request)},
                        {"response", schema(s.response)},
                        {"requestSchema", s.request.dump()},
                        {"responseSchema", s.response.dump()}});
  }
  return {{"op", "advertiseServices"}, {"services", std::move(services)}};
}

Json status(int level, const std::string& message) {
  return {{"op", "status"}, {"level", level}, {"message", message}};
}

std::string base64(std::string_view in) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, in.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k)
      v = (v << 8) | (k < n ? static_cast<unsigned char>(in[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

Json parameter_values(Json parameters, const std::optional<std::string>& id) {
  Json j = {{"op", "parameterValues"}, {"parameters", std::move(parameters)}};
  if (id) j["id"] = *id;
  return j;
}

}  // namespace auvtune::server::foxglove
