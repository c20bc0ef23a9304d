// The live simulation without sockets: commands are applied atomically between steps, refused
// ones change nothing, and pacing holds real time.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <future>

#include "io/config_json.hpp"
#include "live_parameters.hpp"
#include "live_sim.hpp"

namespace auvtune::server {
namespace {

const std::string kConfigDir = std::string(AUVTUNE_SOURCE_DIR) + "/config";

struct Harness {
  std::mutex m;
  std::vector<Json> events;
  std::vector<std::shared_ptr<const StateBatch>> batches;
  std::unique_ptr<LiveSim> sim;

  explicit Harness(const char* scenario = "paper-table4", const std::string& config_dir = kConfigDir) {
    auto cfg = io::load_config({config_dir, scenario, {}});
    sim = std::make_unique<LiveSim>(
        cfg, config_dir, 1000.0,
        LiveSim::Hooks{[this](std::shared_ptr<const StateBatch> b) {
                         std::lock_guard l(m);
                         batches.push_back(std::move(b));
                       },
                       [this](Json e) {
                         std::lock_guard l(m);
                         events.push_back(std::move(e));
                       }});
    sim->start();
  }
  CommandResult send(const std::string& type, Json body = nullptr) {
    std::promise<CommandResult> p;
    auto f = p.get_future();
    sim->post({type, std::move(body), "test", [&p](CommandResult r) { p.set_value(std::move(r)); }});
    return f.get();
  }
  LoopSnapshot read_loop() {
    std::promise<LoopSnapshot> p;
    auto f = p.get_future();
    sim->read_loop([&p](LoopSnapshot s) { p.set_value(std::move(s)); });
    return f.get();
  }
  std::vector<double> all_times() {
    std::lock_guard l(m);
    std::vector<double> t;
    for (const auto& b : batches)
      for (const auto& s : b->samples) t.push_back(s.t_s);
    return t;
  }
};

TEST(LiveSim, RefusedGainsChangeNothingAndGoodOnesApplyWhole) {
  Harness h;
  const Json before = h.sim->config_json()["controllers"]["pid"];
  // One bad field spoils the whole document: kp must not change either.
  CommandResult r = h.send("set_gains", {{"controller", "pid"}, {"gains", {{"kp", {1, 2, 3}}, {"ki", {1, 1, -1}}}}});
  ASSERT_FALSE(r.ok);
  EXPECT_EQ(r.error.status, 422);
  EXPECT_EQ(r.error.field, "gains.ki[2]");
  EXPECT_EQ(h.sim->config_json()["controllers"]["pid"], before);
  r = h.send("set_gains", {{"controller", "pid"}, {"gains", {{"kp", {70, 70, 50}}}}});
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_EQ(h.sim->config_json()["controllers"]["pid"]["kp"], Json::parse("[70.0, 70.0, 50.0]"));
  EXPECT_EQ(h.sim->config_json()["controllers"]["pid"]["kd"], before["kd"]);
  std::lock_guard l(h.m);
  ASSERT_FALSE(h.events.empty());
  EXPECT_EQ(h.events.back()["event"], "gains");
  EXPECT_EQ(h.events.back()["by"], "test");
}

// set_parameters (the Foxglove endpoint's setParameters): one bad value among good ones for
// three different commands refuses the set and changes nothing; a good set applies all of it,
// with each part's event, and the listing reads the new values back by the same names.
TEST(LiveSim, SetParametersIsAllOrNothingAcrossGainsControllerAndSetpoint) {
  Harness h;
  h.send("pause");
  const Json before = h.sim->config_json();
  CommandResult r = h.send("set_parameters", {{"parameters",
                                               {{"controllers.pid.kp", {70, 70, 50}},
                                                {"controllers.active", "adaptive"},
                                                {"setpoint.theta_deg", 20},
                                                {"controllers.adaptive.gamma", {1, 1, 1, 1, 1, -1}}}}});
  ASSERT_FALSE(r.ok);
  EXPECT_EQ(r.error.status, 422);
  EXPECT_EQ(r.error.field, "controllers.adaptive.gamma[5]");
  EXPECT_EQ(h.sim->config_json(), before);
  for (const Json& bad : {Json{{"controllers.pid.nope", 1}}, Json{{"controllers.pid.inertia_estimate_from", "vehicle"}},
                          Json{{"controllers.active", "lqr"}}, Json{{"setpoint.t", 3}}, Json::object()}) {
    r = h.send("set_parameters", {{"parameters", bad}});
    EXPECT_FALSE(r.ok) << bad.dump();
    EXPECT_EQ(h.sim->config_json(), before) << bad.dump();
  }
  {
    std::lock_guard l(h.m);
    h.events.clear();
  }
  r = h.send("set_parameters", {{"parameters",
                                 {{"controllers.pid.kp", {70, 70, 50}},
                                  {"controllers.active", "adaptive"},
                                  {"setpoint.theta_deg", 20}}}});
  ASSERT_TRUE(r.ok) << r.error.field << ": " << r.error.message;
  const Json after = h.sim->config_json();
  EXPECT_EQ(after["controllers"]["pid"]["kp"], Json::parse("[70.0, 70.0, 50.0]"));
  EXPECT_EQ(after["controller"], "adaptive");
  const Json values = live_parameter_values(after, h.sim->status().t_s);
  auto value = [&](const std::string& name) {
    for (const Json& p : values)
      if (p["name"] == name) return p;
    return Json();
  };
  EXPECT_EQ(value("controllers.pid.kp")["value"], Json::parse("[70.0, 70.0, 50.0]"));
  EXPECT_EQ(value("controllers.pid.kp")["type"], "float64_array");
  EXPECT_EQ(value("controllers.active")["value"], "adaptive");
  EXPECT_EQ(value("setpoint.theta_deg")["value"], 20.0);
  EXPECT_EQ(value("setpoint.theta_deg")["type"], "float64");
  EXPECT_EQ(value("setpoint.psi_deg")["value"], before["live"]["schedule"][0]["psi_deg"]);
  EXPECT_TRUE(value("controllers.pid.inertia_estimate_from").is_null());  // derived: not a parameter
  std::vector<std::string> names;
  {
    std::lock_guard l(h.m);
    for (const Json& e : h.events) names.push_back(e["event"]);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"gains", "controller", "setpoint"}));
}

TEST(LiveSim, LoopSnapshotFollowsTheCommandsBeforeItAndHoldsTogether) {
  Harness h;
  // An acknowledged gain change is in the next snapshot (GET /api/analysis after PUT gains).
  ASSERT_TRUE(h.send("set_gains", {{"controller", "pid"}, {"gains", {{"kp", {70, 70, 50}}}}}).ok);
  LoopSnapshot s = h.read_loop();
  EXPECT_EQ(s.config.controllers.pid.kp, engine::Vec3(70, 70, 50));
  EXPECT_FALSE(s.fault);
  // Paused, it is still answered, and the time, the state and the status agree.
  ASSERT_TRUE(h.send("pause").ok);
  s = h.read_loop();
  const LiveStatus st = h.sim->status();
  EXPECT_EQ(s.t_s, st.t_s);
  EXPECT_EQ(s.state.step, st.steps);
  // The setpoint is the one held now: after a set_setpoint and its smoothing, the new one.
  ASSERT_TRUE(h.send("resume").ok);
  ASSERT_TRUE(h.send("set_speed", {{"speed", "max"}}).ok);
  ASSERT_TRUE(h.send("set_setpoint", {{"theta_deg", 20.0}, {"u", 0.3}}).ok);
  const double t_set = h.sim->status().t_s;
  for (int i = 0; i < 500 && h.sim->status().t_s < t_set + 4.0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  s = h.read_loop();
  EXPECT_NEAR(s.setpoint_deg.y(), 20.0, 1e-9);
  EXPECT_NEAR(s.speed_mps, 0.3, 1e-12);
  EXPECT_NEAR(s.state.x.w_B_radps.norm(), 0.0, 0.05);  // it holds the setpoint by now
}

TEST(LiveSim, PacesAtRealTimeWithoutGapsOrDuplicates) {
  Harness h;
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const LiveStatus st = h.sim->status();
  // Generous bound: the point is 1x, not 10x or 0.1x (timing proper is in bench/).
  EXPECT_GT(st.t_s, 0.5 * wall);
  EXPECT_LT(st.t_s, 1.5 * wall + 0.05);
  const auto t = h.all_times();
  ASSERT_GT(t.size(), 100u);
  for (size_t i = 1; i < t.size(); ++i) ASSERT_NEAR(t[i] - t[i - 1], 0.001, 1e-9) << i;
}

TEST(LiveSim, PauseStepResume) {
  Harness h;
  ASSERT_TRUE(h.send("pause").ok);
  const double t_paused = h.sim->status().t_s;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(h.sim->status().t_s, t_paused);
  CommandResult r = h.send("step", {{"steps", 10}});
  ASSERT_TRUE(r.ok) << r.error.message;
  EXPECT_NEAR(h.sim->status().t_s, t_paused + 0.010, 1e-9);
  ASSERT_TRUE(h.send("resume").ok);
  r = h.send("step");
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error.status, 409);
}

TEST(LiveSim, SetpointMovesTheVehicle) {
  Harness h;
  ASSERT_TRUE(h.send("set_speed", {{"speed", "max"}}).ok);
  ASSERT_TRUE(h.send("set_setpoint", {{"theta_deg", 20.0}}).ok);
  const double t_set = h.sim->status().t_s;
  // Wait on simulated time, not wall time: a loaded machine runs "max" slower.
  for (int i = 0; i < 500 && h.sim->status().t_s < t_set + 4.0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(h.send("pause").ok);
  const Json s = h.sim->state_json()["sample"];
  EXPECT_NEAR(s["theta"].get<double>(), 20.0, 1.0);
  EXPECT_NEAR(s["theta_d"].get<double>(), 20.0, 1e-9);
}

TEST(LiveSim, BadCommandsAreRefusedWithTheField) {
  Harness h;
  CommandResult r = h.send("set_speed", {{"speed", 1000}});
  EXPECT_EQ(r.error.field, "speed");
  r = h.send("reset", {{"scenario", "../../etc/passwd"}});
  EXPECT_EQ(r.error.status, 422);
  EXPECT_EQ(r.error.field, "scenario");
  r = h.send("set_schedule", {{"schedule", {{{"t", 0}}, {{"t", 2}}, {{"t", 1}}}}});
  EXPECT_EQ(r.error.field, "schedule[2].t");
  r = h.send("set_controller", {{"controller", "lqr"}});
  EXPECT_EQ(r.error.field, "controller");
  r = h.send("pause", {{"now", true}});
  EXPECT_EQ(r.error.field, "now");
  r = h.send("launch");
  EXPECT_EQ(r.error.status, 400);
  EXPECT_TRUE(h.sim->status().running);
}

TEST(LiveSim, DivergenceLatchesAFaultThatResetClears) {
  // Saturation keeps every live gain change bounded, so the diverging case is a scenario: a
  // vehicle whose true inertia is 250 times below the PID's estimate (set, or it would follow).
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "auvtune-live-diverge";
  fs::remove_all(dir);
  fs::copy(kConfigDir, dir, fs::copy_options::recursive);
  {
    std::ofstream f(dir / "scenarios" / "diverge.json");
    f << R"({"vehicle": {"inertia": [0.001, 0.001, 0.001]},
            "controllers": {"pid": {"inertia_estimate": [0.2568, 0.3841, 0.3716]}}})";
  }
  Harness h("paper-table4", dir.string());
  ASSERT_TRUE(h.send("set_speed", {{"speed", "max"}}).ok);
  ASSERT_TRUE(h.send("reset", {{"scenario", "diverge"}}).ok);
  for (int i = 0; i < 100 && !h.sim->status().fault; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const LiveStatus st = h.sim->status();
  ASSERT_TRUE(st.fault.has_value());
  EXPECT_FALSE(st.running);
  EXPECT_EQ(h.send("resume").error.status, 409);
  ASSERT_TRUE(h.send("reset", {{"scenario", "paper-table4"}}).ok);
  EXPECT_FALSE(h.sim->status().fault.has_value());
  ASSERT_TRUE(h.send("resume").ok);
  fs::remove_all(dir);
  std::lock_guard l(h.m);
  bool saw_fault = false;
  for (const auto& e : h.events) saw_fault |= e["event"] == "fault";
  EXPECT_TRUE(saw_fault);
}

}  // namespace
}  // namespace auvtune::server
