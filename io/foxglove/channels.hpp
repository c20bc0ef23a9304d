// The channels a run publishes to Foxglove (issue 15): one catalogue that the MCAP recordings
// (io/mcap_recording.hpp) and the Foxglove WebSocket endpoint share, so that a live session and
// a recorded file show the same topics with the same schemas.
//
// Every channel is `json` encoded with a `jsonschema` schema. The auvtune.* schemas are this
// project's (type object, every field's unit in its description and, where it has one, in its
// key: "rates_radps", "torque_Nm"); foxglove.FrameTransform, foxglove.SceneUpdate and foxglove.Log
// follow the JSON schemas Foxglove publishes for those types (field names, types, required lists
// and enumerations), so that the 3D and Log panels read them.
//
//   /auv/state      auvtune.State           every recorded control sample: attitude (quaternion
//                                           and ZYX Euler degrees), desired Euler angles, error,
//                                           body rates, NED position, body velocity, the torque
//                                           command, demanded and achieved torque, contact; the
//                                           measured state, disturbance torque and current when
//                                           those parts of the plant are on (PLANT.md)
//   /auv/setpoint   auvtune.Setpoint        every recorded sample: R_d(t), w_d, dw_d, surge speed
//   /auv/metrics    auvtune.SegmentMetrics  one per setpoint segment, at its end (MODEL.md)
//   /auv/theta_hat  auvtune.ThetaHat        every recorded sample, adaptive controller only
//   /auv/thrusters  auvtune.Thrusters       every recorded sample, thruster plant only
//   /auv/events     foxglove.Log            contact begins and ends, the fault that ends a run
//   /tf             foxglove.FrameTransform two per recorded sample: ned -> base_link (the
//                                           vehicle) and ned -> base_link_desired (R_d(t) at the
//                                           vehicle's position)
//   /scene          foxglove.SceneUpdate    once at the start: the tank walls (frame ned) and the
//                                           vehicle (frame base_link: its collision box, and the
//                                           mesh of assets/auv.obj as a model when given)
//
// Times: a message's timestamp fields and its MCAP log and publish time are the simulated time
// (time_ns), not the wall clock.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "io/config_json.hpp"
#include "io/engine_types.hpp"
#include "metrics.hpp"
#include "simulation.hpp"

namespace auvtune::io::foxglove {

enum class Channel : std::uint8_t {
  kState,
  kSetpoint,
  kMetrics,
  kThetaHat,
  kThrusters,
  kEvents,
  kTf,
  kScene,
};
inline constexpr int kChannelCount = 8;

inline constexpr std::string_view kMessageEncoding = "json";
inline constexpr std::string_view kSchemaEncoding = "jsonschema";
// Frame names of /tf and /scene.
inline constexpr std::string_view kWorldFrame = "ned";
inline constexpr std::string_view kBodyFrame = "base_link";
inline constexpr std::string_view kDesiredFrame = "base_link_desired";

struct ChannelSpec {
  Channel id;
  std::string_view topic;        // "/auv/state"
  std::string_view schema_name;  // "auvtune.State", "foxglove.FrameTransform"
};

// All channels, in the order of Channel.
const std::array<ChannelSpec, kChannelCount>& channel_specs();
const ChannelSpec& spec(Channel c);
// The channel's JSON Schema document as compact text (built once; the same bytes every call).
const std::string& schema_text(Channel c);
// The channels a run of `cfg` publishes, in Channel order: Theta-hat only with the adaptive
// controller, thrusters only with the thruster plant.
std::vector<Channel> channels_of(const Config& cfg);

// Simulated time in nanoseconds (rounded), for log time, publish time and the timestamp fields.
std::uint64_t time_ns(double t_s);

// foxglove.Log levels.
enum class LogLevel : int {
  kUnknown = 0,
  kDebug = 1,
  kInfo = 2,
  kWarning = 3,
  kError = 4,
  kFatal = 5
};

namespace detail {
// A message's text: the first `size` bytes of `bytes`, which only grows. The encoder writes
// through a pointer into it, without std::string's resize and capacity check per piece (those
// were a fifth of the encoding's time).
struct Text {
  std::string bytes;
  std::size_t size = 0;
  std::string_view view() const { return {bytes.data(), size}; }
};
}  // namespace detail

// The per-sample messages of one control sample, written as JSON text directly (no JSON object
// is built: this runs at the control rate). Numbers are written with at most 9 decimals (fixed
// point, trailing zeros dropped), except the Euler angles of the state's attitude and desired
// attitude, which are the shortest text that reads back as the engine's double (so that they
// agree with the run CSV's %.6f exactly); a value that is not finite is written as null. Each
// number is formatted once and its text reused: the position and quaternion of /tf are the
// bytes of /auv/state's. The auvtune.* messages carry the time as "t" (s); the foxglove.* ones
// as their timestamp {sec, nsec}.
class SampleEncoder {
 public:
  explicit SampleEncoder(const Config& cfg);
  // What a live session changes under a recording: the plant's parts and the controller (the
  // contact state and the time offset are kept).
  void reconfigure(const Config& cfg);
  void set_adaptive(bool adaptive) {
    adaptive_ = adaptive;
    if (!adaptive) theta_hat_.size = 0;
  }
  // Added to every timestamp and log time (a live recording across resets runs on).
  void set_time_offset_ns(std::uint64_t ns) { offset_ns_ = ns; }
  std::uint64_t time_offset_ns() const { return offset_ns_; }

  // Encodes `s`; `c` is the controller's telemetry at that sample (Theta-hat). The views below
  // stay valid until the next call.
  void encode(const ControlSample& s, const ControllerTelemetry& c);

  std::uint64_t log_time_ns() const { return t_ns_; }
  std::string_view state() const { return state_.view(); }
  std::string_view setpoint() const { return setpoint_.view(); }
  std::string_view tf_body() const { return tf_body_.view(); }
  std::string_view tf_desired() const { return tf_desired_.view(); }
  // Empty when the run publishes no such channel (channels_of).
  std::string_view theta_hat() const { return theta_hat_.view(); }
  std::string_view thrusters() const { return thrusters_.view(); }
  // foxglove.Log messages of this sample: contact began (warning) or ended (info). Usually none.
  const std::vector<std::string>& events() const { return events_; }

 private:
  bool sensors_ = false, disturbance_ = false, current_ = false, adaptive_ = false;
  bool actuators_modelled_ =
      false;  // the plant's torque differs from the command (thrusters, a tighter box)
  int thrusters_count_ = 0;
  bool in_contact_ = false;
  std::uint64_t t_ns_ = 0, offset_ns_ = 0;
  detail::Text stamp_, state_, setpoint_, tf_body_, tf_desired_, theta_hat_, thrusters_;
  std::vector<std::string> events_;
};

// A foxglove.Log message (name "auvtune", no file or line).
std::string log_message(double t_s, LogLevel level, std::string_view text);
// The /auv/metrics message of a segment: io::to_json(SegmentMetrics) (results_json.hpp) and the
// controller's name; its log time is the segment's end (t_end_s).
std::string segment_metrics_message(const SegmentMetrics& m, ControllerKind controller);
// The /scene message: entity "tank" (six wall cubes in ned, as the contact model places them)
// and entity "vehicle" (frame-locked to base_link: the collision box, and `mesh_obj`, the text
// of an OBJ file in body axes, as an embedded model/obj scaled per axis to span the box as the
// scene renderer does; no model if empty or without vertices).
std::string scene_update_message(const Config& cfg, std::string_view mesh_obj, double t_s = 0.0);

}  // namespace auvtune::io::foxglove
