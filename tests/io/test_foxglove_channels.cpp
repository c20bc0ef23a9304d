// The Foxglove channel catalogue (io/foxglove/channels.hpp, issue 15): the schemas are JSON
// Schema objects with a unit in every auvtune.* leaf's description, the foxglove.* ones have the
// fields and required lists of Foxglove's types, and the per-sample encoder writes JSON that
// parses back to the engine's exact doubles and matches its schema's required fields.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <string>

#include "io/config_json.hpp"
#include "io/foxglove/channels.hpp"
#include "io/json_text.hpp"
#include "runner.hpp"

using auvtune::engine::Vec3;

namespace {

using namespace auvtune;
using io::Json;
using io::foxglove::Channel;
namespace fg = io::foxglove;

Json schema(Channel c) { return io::parse_json(fg::schema_text(c)); }

// A foxglove message's timestamp in ns.
std::uint64_t tf_ns(std::string_view message) {
  const Json j = io::parse_json(message);
  return j["timestamp"]["sec"].get<std::uint64_t>() * 1000000000u + j["timestamp"]["nsec"].get<std::uint64_t>();
}

// Every leaf property (a number, integer or boolean) of an auvtune.* schema names its unit, or
// says it has none; strings and booleans need none.
void ExpectUnits(const Json& node, const std::string& path) {
  if (node.contains("properties")) {
    for (const auto& [k, v] : node["properties"].items()) ExpectUnits(v, path + "." + k);
    return;
  }
  if (node.contains("items")) ExpectUnits(node["items"], path + "[]");
  ASSERT_TRUE(node.contains("description")) << path;
  const std::string type = node.contains("type") ? node["type"].dump() : "";
  if (type.find("number") == std::string::npos) return;
  const std::string d = node["description"].get<std::string>();
  static const char* kUnits[] = {", s", "deg", "rad/s", "m/s", ", m", "N m", ", N", "kg m^2",
                                 "dimensionless", "%", "0 to 1", "N^2 m^2 s", " s", "m"};
  bool found = false;
  for (const char* u : kUnits) found = found || d.find(u) != std::string::npos;
  EXPECT_TRUE(found) << path << ": " << d;
}

// The required fields of `s` are present in `m`, recursively through objects.
void ExpectRequired(const Json& s, const Json& m, const std::string& path) {
  if (!s.contains("properties")) return;
  ASSERT_TRUE(m.is_object()) << path;
  for (const auto& k : s.value("required", Json::array())) {
    ASSERT_TRUE(m.contains(k.get<std::string>())) << path << "." << k;
  }
  for (const auto& [k, v] : m.items()) {
    ASSERT_TRUE(s["properties"].contains(k)) << path << "." << k << " is not in the schema";
    ExpectRequired(s["properties"][k], v, path + "." + k);
  }
}

TEST(FoxgloveChannels, CatalogueAndSchemas) {
  std::set<std::string> topics;
  for (const auto& c : fg::channel_specs()) {
    topics.insert(std::string(c.topic));
    const Json j = schema(c.id);
    EXPECT_EQ(j["type"], "object") << c.topic;
    EXPECT_EQ(j["title"], std::string(c.schema_name)) << c.topic;
    if (c.schema_name.starts_with("auvtune.")) ExpectUnits(j, std::string(c.topic));
  }
  EXPECT_EQ(topics, (std::set<std::string>{"/auv/state", "/auv/setpoint", "/auv/metrics",
                                           "/auv/theta_hat", "/auv/thrusters", "/auv/events",
                                           "/tf", "/scene"}));
  // Foxglove's own types: its field names and required lists.
  const Json tf = schema(Channel::kTf);
  EXPECT_EQ(tf["required"], Json::parse(R"(["timestamp","parent_frame_id","child_frame_id","translation","rotation"])"));
  EXPECT_EQ(tf["properties"]["rotation"]["required"], Json::parse(R"(["x","y","z","w"])"));
  EXPECT_EQ(tf["properties"]["timestamp"]["properties"]["nsec"]["maximum"], 999999999);
  const Json log = schema(Channel::kEvents);
  EXPECT_EQ(log["required"], Json::parse(R"(["timestamp","level","message","name","file","line"])"));
  EXPECT_EQ(log["properties"]["level"]["oneOf"][4]["title"], "ERROR");
  EXPECT_EQ(log["properties"]["level"]["oneOf"][4]["const"], 4);
  const Json scene = schema(Channel::kScene);
  EXPECT_EQ(scene["required"], Json::parse(R"(["deletions","entities"])"));
  const Json entity = scene["properties"]["entities"]["items"];
  EXPECT_EQ(entity["title"], "foxglove.SceneEntity");
  EXPECT_EQ(entity["required"], Json::parse(R"(["timestamp","frame_id","id","lifetime","frame_locked","metadata","arrows","cubes","spheres","cylinders","lines","triangles","texts","models"])"));
  EXPECT_EQ(entity["properties"]["models"]["items"]["required"],
            Json::parse(R"(["pose","scale","color","override_color","url","media_type","data"])"));
  EXPECT_EQ(entity["properties"]["models"]["items"]["properties"]["data"]["contentEncoding"], "base64");
  EXPECT_EQ(entity["properties"]["lines"]["items"]["properties"]["type"]["oneOf"][2]["title"], "LINE_LIST");
  // The same bytes every call (the MCAP schema record and the WebSocket advertisement agree).
  EXPECT_EQ(&fg::schema_text(Channel::kState), &fg::schema_text(Channel::kState));
}

TEST(FoxgloveChannels, ChannelsOfAConfig) {
  engine::Config cfg;
  auto topics = [](const engine::Config& c) {
    std::vector<std::string> v;
    for (Channel ch : fg::channels_of(c)) v.emplace_back(fg::spec(ch).topic);
    return v;
  };
  EXPECT_EQ(topics(cfg), (std::vector<std::string>{"/auv/state", "/auv/setpoint", "/auv/metrics",
                                                   "/auv/events", "/tf", "/scene"}));
  cfg.controller = engine::ControllerKind::kAdaptive;
  EXPECT_EQ(topics(cfg)[3], "/auv/theta_hat");
  EXPECT_EQ(fg::time_ns(1.234), 1234000000u);
  EXPECT_EQ(fg::time_ns(0.001 * 7), 7000000u);
  EXPECT_EQ(fg::time_ns(-1.0), 0u);
}

TEST(FoxgloveChannels, SampleMessagesCarryTheEnginesDoubles) {
  io::LoadRequest req{AUVTUNE_SOURCE_DIR "/config", "paper-table4", {}};
  for (const char* controller : {"pid", "adaptive"}) {
    req.sets.push_back(std::string("controller=\"") + controller + "\"");
    const engine::Config cfg = io::load_config(req);
    engine::Simulation sim(cfg);
    fg::SampleEncoder enc(cfg);
    const Json state_schema = schema(Channel::kState), tf_schema = schema(Channel::kTf);
    const Json sp_schema = schema(Channel::kSetpoint), th_schema = schema(Channel::kThetaHat);
    long n = 0;
    engine::run_to_end(sim, [&](const engine::ControlSample& s) {
      enc.encode(s, sim.controller().telemetry());
      if (n++ % 997 != 0) return;  // a handful, across the segments
      const Json st = io::parse_json(enc.state());
      ExpectRequired(state_schema, st, "state");
      const double deg = 180.0 / std::numbers::pi;
      // The Euler angles exactly; the rest to 9 decimals.
      EXPECT_EQ(st["attitude"]["euler_deg"]["pitch"].get<double>(), s.euler_rad.y() * deg);
      EXPECT_EQ(st["attitude"]["euler_deg"]["yaw"].get<double>(), s.euler_rad.z() * deg);
      EXPECT_EQ(st["attitude_desired"]["euler_deg"]["yaw"].get<double>(), s.euler_d_rad.z() * deg);
      EXPECT_NEAR(st["t"].get<double>(), s.t_s, 1e-12);
      EXPECT_NEAR(st["attitude"]["quaternion"]["w"].get<double>(), s.x.q_NB.w(), 5.01e-10);
      EXPECT_NEAR(st["position_m"]["x"].get<double>(), s.x.p_N_m.x(), 5.01e-10);
      EXPECT_NEAR(st["torque_Nm"]["z"].get<double>(), s.tau_B_Nm.z(), 5.01e-10);
      EXPECT_EQ(st["torque_achieved_Nm"], st["torque_Nm"]);
      EXPECT_EQ(fg::time_ns(st["t"].get<double>()), enc.log_time_ns());
      EXPECT_EQ(tf_ns(enc.tf_body()), enc.log_time_ns());
      EXPECT_EQ(st["segment"], s.setpoint.segment);
      const Json tf = io::parse_json(enc.tf_body());
      ExpectRequired(tf_schema, tf, "tf");
      EXPECT_EQ(tf["child_frame_id"], "base_link");
      EXPECT_EQ(tf["rotation"]["z"], st["attitude"]["quaternion"]["z"]) << "the same text";
      EXPECT_EQ(tf["translation"], st["position_m"]);
      const Json tfd = io::parse_json(enc.tf_desired());
      EXPECT_EQ(tfd["child_frame_id"], "base_link_desired");
      EXPECT_NEAR(tfd["rotation"]["w"].get<double>(), s.setpoint.attitude.q_ND.w(), 5.01e-10);
      const Json sp = io::parse_json(enc.setpoint());
      ExpectRequired(sp_schema, sp, "setpoint");
      if (cfg.controller == engine::ControllerKind::kAdaptive) {
        const Json th = io::parse_json(enc.theta_hat());
        ExpectRequired(th_schema, th, "theta_hat");
        EXPECT_NEAR(th["theta_hat"]["I_yy_kgm2"].get<double>(),
                    sim.controller().telemetry().theta_hat[2], 5.01e-10);
      } else {
        EXPECT_TRUE(enc.theta_hat().empty());
      }
      EXPECT_TRUE(enc.thrusters().empty());
    });
    EXPECT_GT(n, 5000);
  }
}

TEST(FoxgloveChannels, ThrustersAndPlantTerms) {
  io::LoadRequest req{AUVTUNE_SOURCE_DIR "/config", "pool-realistic", {}};
  const engine::Config cfg = io::load_config(req);
  ASSERT_TRUE(cfg.plant.thrusters());
  engine::Simulation sim(cfg);
  fg::SampleEncoder enc(cfg);
  const Json state_schema = schema(Channel::kState), thr_schema = schema(Channel::kThrusters);
  long n = 0;
  engine::run_to_end(sim, [&](const engine::ControlSample& s) {
    enc.encode(s, sim.controller().telemetry());
    if (n++ % 97 != 0) return;
    const Json st = io::parse_json(enc.state());
    ExpectRequired(state_schema, st, "state");
    EXPECT_NEAR(st["torque_achieved_Nm"]["x"].get<double>(), s.plant.tau_achieved_B_Nm.x(), 5.01e-10);
    EXPECT_EQ(st.contains("measured"), cfg.plant.sensors.enabled);
    EXPECT_EQ(st.contains("current_ned_mps"), cfg.plant.current.enabled);
    const Json th = io::parse_json(enc.thrusters());
    ExpectRequired(thr_schema, th, "thrusters");
    ASSERT_EQ(th["thrust_N"].size(), cfg.plant.actuators.thrusters.size());
    EXPECT_NEAR(th["thrust_N"][0].get<double>(), s.plant.thrust_N[0], 5.01e-10);
  });
}

TEST(FoxgloveChannels, EventsMetricsAndScene) {
  const Json log = io::parse_json(fg::log_message(2.5, fg::LogLevel::kError, "diverged \"x\""));
  ExpectRequired(schema(Channel::kEvents), log, "log");
  EXPECT_EQ(log["level"], 4);
  EXPECT_EQ(log["timestamp"]["sec"], 2);
  EXPECT_EQ(log["timestamp"]["nsec"], 500000000);
  EXPECT_EQ(log["message"], "diverged \"x\"");

  engine::SegmentMetrics m;
  m.index = 3;
  m.t_end_s = 20.0;
  const Json mj = io::parse_json(fg::segment_metrics_message(m, engine::ControllerKind::kPid));
  ExpectRequired(schema(Channel::kMetrics), mj, "metrics");
  EXPECT_EQ(mj["index"], 3);
  EXPECT_EQ(mj["controller"], "pid");

  engine::Config cfg;
  const std::string obj = "v -1 -2 -3\nv 1 2 3\nf 1 2 2\n";
  const Json sc = io::parse_json(fg::scene_update_message(cfg, obj));
  ExpectRequired(schema(Channel::kScene), sc, "scene");
  ASSERT_EQ(sc["entities"].size(), 2u);
  EXPECT_EQ(sc["entities"][0]["frame_id"], "ned");
  EXPECT_EQ(sc["entities"][0]["cubes"].size(), 6u);
  const Json model = sc["entities"][1]["models"][0];
  EXPECT_EQ(model["media_type"], "model/obj");
  EXPECT_EQ(model["data"], "diAtMSAtMiAtMwp2IDEgMiAzCmYgMSAyIDIK");  // base64 of obj
  EXPECT_DOUBLE_EQ(model["scale"]["x"].get<double>(), cfg.vehicle.size_m.x() / 2.0);
  EXPECT_DOUBLE_EQ(model["scale"]["z"].get<double>(), cfg.vehicle.size_m.z() / 6.0);
  // No mesh: the box alone.
  const Json bare = io::parse_json(fg::scene_update_message(cfg, ""));
  EXPECT_TRUE(bare["entities"][1]["models"].empty());
}

// The numbers' text: at most 9 decimals, trailing zeros dropped, rounded half away from zero;
// large values and the Euler angles as the shortest round-trip text; null for what is not finite.
TEST(FoxgloveChannels, NumberText) {
  engine::Config cfg;
  fg::SampleEncoder enc(cfg);
  engine::ControlSample s;
  s.x.p_N_m = Vec3(0.4, -12.0, 4.6258e-05);
  s.x.v_B_mps = Vec3(1e10, -1e-12, 0.1234567895);
  s.x.w_B_radps = Vec3(std::nan(""), -0.0, 2.0000000004);
  s.euler_rad = Vec3(0.1, 0.2, 0.3);
  enc.encode(s, engine::ControllerTelemetry{});
  const std::string st(enc.state());
  EXPECT_NE(st.find(R"("position_m":{"x":0.4,"y":-12,"z":0.000046258})"), std::string::npos) << st;
  EXPECT_NE(st.find(R"("velocity_mps":{"u":1e+10,"v":0,"w":0.12345679})"), std::string::npos) << st;
  EXPECT_NE(st.find(R"("rates_radps":{"p":null,"q":0,"r":2})"), std::string::npos) << st;
  const Json j = io::parse_json(st);
  const double deg = 180.0 / std::numbers::pi;
  EXPECT_EQ(j["attitude"]["euler_deg"]["roll"].get<double>(), 0.1 * deg);
  EXPECT_EQ(j["attitude"]["euler_deg"]["yaw"].get<double>(), 0.3 * deg);
}

}  // namespace
