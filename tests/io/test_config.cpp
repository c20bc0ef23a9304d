// In-process tests of the config layer (io/config_json): the shipped files, the JSON round
// trip, --set overrides and every class of bad input the issue lists (exit 2 in the CLI is
// covered by test_cli; here we check the ConfigError itself: field, value, range, one line).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "config.hpp"
#include "io/config_json.hpp"

namespace auvtune::engine {
namespace {

namespace fs = std::filesystem;
using io::Json;

const std::string kConfigDir = std::string(AUVTUNE_SOURCE_DIR) + "/config";

io::LoadRequest Request(const std::string& scenario = "paper-table4",
                        std::vector<std::string> sets = {}) {
  return io::LoadRequest{kConfigDir, scenario, std::move(sets)};
}

Json ReadJsonFile(const fs::path& path) {
  std::ifstream in(path);
  return Json::parse(in);
}

// The paper's nominal parameter vector (Ixx, a_p, Iyy, a_q, Izz, a_r) of MODEL.md (38) and
// Table 3: theta_max is four times it.
Vec6 NominalTheta() { return (Vec6() << 0.2568, 0.29, 0.3841, 0.531, 0.3716, 0.345).finished(); }

void ExpectVec3(const Vec3& v, double x, double y, double z) {
  EXPECT_DOUBLE_EQ(v.x(), x);
  EXPECT_DOUBLE_EQ(v.y(), y);
  EXPECT_DOUBLE_EQ(v.z(), z);
}

// Runs `load` and checks that it throws a ConfigError whose field() is `field` and whose what()
// is one line containing every string in `parts` (the field, the value, the valid range).
template <class F>
void ExpectConfigError(F load, const std::string& field, const std::vector<std::string>& parts) {
  try {
    load();
    ADD_FAILURE() << "expected ConfigError for " << field;
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.field(), field) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message is not one line: " << what;
    for (const auto& p : parts) EXPECT_NE(what.find(p), std::string::npos) << p << " in: " << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError for " << field << ", got another exception: "
                  << e.what();
  }
}

void ExpectSetError(const std::vector<std::string>& sets, const std::string& field,
                    const std::vector<std::string>& parts) {
  ExpectConfigError([&] { io::load_config(Request("paper-table4", sets)); }, field, parts);
}

// A private folder per test, so parallel ctest runs never share a scenario file.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "auvtune_config_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }

  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------
// Shipped files

TEST(ShippedConfig, PaperTable4LoadsPaperVehicleAndGains) {
  const Config c = io::load_config(Request("paper-table4"));
  EXPECT_EQ(c.controller, ControllerKind::kPid);

  // Table 1 and (38), Table 3.
  EXPECT_DOUBLE_EQ(c.vehicle.mass_kg, 16.0);
  ExpectVec3(c.vehicle.size_m, 0.525, 0.406, 0.395);
  ExpectVec3(c.vehicle.inertia_kgm2, 0.2568, 0.3841, 0.3716);
  ExpectVec3(c.vehicle.damping_quadratic_Nms2, 0.29, 0.531, 0.345);
  ExpectVec3(c.vehicle.damping_linear_Nms, 0.291, 0.373, 0.125);

  // The paper's PID gains and Table 5's adaptive gains.
  ExpectVec3(c.controllers.pid.kp, 60, 60, 45);
  ExpectVec3(c.controllers.pid.kd, 35, 35, 25);
  ExpectVec3(c.controllers.pid.ki, 10, 10, 5);
  EXPECT_EQ(c.controllers.pid.error_frame, ErrorFrame::kBody);
  ExpectVec3(c.controllers.pid.inertia_estimate_kgm2, 0.2568, 0.3841, 0.3716);
  ExpectVec3(c.controllers.adaptive.kd, 20, 10, 10);
  ExpectVec3(c.controllers.adaptive.lambda, 25, 20, 20);
  const double gamma[6] = {20, 20, 15, 15, 15, 15};
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(c.controllers.adaptive.gamma[i], gamma[i]) << i;
    EXPECT_DOUBLE_EQ(c.controllers.adaptive.theta0[i], 0.0) << i;
    EXPECT_NEAR(c.controllers.adaptive.theta_max[i], 4.0 * NominalTheta()[i], 1e-12) << i;
  }
  EXPECT_EQ(c.controllers.adaptive.regressor, Regressor::kReference);
  EXPECT_DOUBLE_EQ(c.controllers.rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(c.controllers.torque_limit_Nm, 50.0);
  EXPECT_DOUBLE_EQ(c.physics.dt_s, 0.001);
  EXPECT_EQ(c.control_ratio(), 1);
}

TEST(ShippedConfig, PaperTable4ScenarioIsTable4InOpenWaterTank) {
  const Config c = io::load_config(Request("paper-table4"));
  EXPECT_EQ(c.scenario.name, "paper-table4");
  EXPECT_DOUBLE_EQ(c.scenario.duration_s, 50.0);
  ASSERT_EQ(c.scenario.schedule.size(), 10u);
  const auto table4 = paper_table4_schedule();
  ASSERT_EQ(table4.size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_DOUBLE_EQ(c.scenario.schedule[i].t_s, 5.0 * i) << i;
    EXPECT_DOUBLE_EQ(c.scenario.schedule[i].u_mps, table4[i].u_mps) << i;
    EXPECT_DOUBLE_EQ(c.scenario.schedule[i].phi_deg, table4[i].phi_deg) << i;
    EXPECT_DOUBLE_EQ(c.scenario.schedule[i].theta_deg, table4[i].theta_deg) << i;
    EXPECT_DOUBLE_EQ(c.scenario.schedule[i].psi_deg, table4[i].psi_deg) << i;
  }
  // Spot values of Table 4 so that a wrong built-in table cannot pass by agreeing with itself.
  EXPECT_DOUBLE_EQ(c.scenario.schedule[2].theta_deg, -40.0);
  EXPECT_DOUBLE_EQ(c.scenario.schedule[6].theta_deg, 60.0);
  EXPECT_DOUBLE_EQ(c.scenario.schedule[6].psi_deg, -35.0);
  EXPECT_DOUBLE_EQ(c.scenario.schedule[0].u_mps, 0.4);
  ExpectVec3(c.tank.size_m, 30, 10, 10);
  ExpectVec3(c.tank.center_m, 0, 0, 0);
  ExpectVec3(c.scenario.initial.position_m, -12, 0, 0);
  ExpectVec3(c.scenario.initial.euler_deg, 0, 0, 0);
  EXPECT_FALSE(c.scenario.smoothing.enabled);
}

TEST(ShippedConfig, TankBumpIsSameScheduleInSmallTank) {
  const Config bump = io::load_config(Request("tank-bump"));
  const Config paper = io::load_config(Request("paper-table4"));
  EXPECT_EQ(bump.scenario.name, "tank-bump");
  ExpectVec3(bump.tank.size_m, 4, 3, 2.5);
  ASSERT_EQ(bump.scenario.schedule.size(), paper.scenario.schedule.size());
  EXPECT_EQ(io::to_json(bump)["scenario"]["schedule"], io::to_json(paper)["scenario"]["schedule"]);
  // The start must be inside the 4 m tank, and everything but tank and start is shared.
  EXPECT_LT(std::abs(bump.scenario.initial.position_m.x()), 2.0 - 0.5 * 0.525);
  EXPECT_EQ(io::to_json(bump)["controllers"], io::to_json(paper)["controllers"]);
  EXPECT_EQ(io::to_json(bump)["vehicle"], io::to_json(paper)["vehicle"]);
}

// The section files must say exactly what the struct defaults say (the defaults are the schema;
// a drift between them would make the CLI and an in-process Config{} disagree).
TEST(ShippedConfig, SectionFilesEqualStructDefaults) {
  const Json defaults = io::to_json(Config{});
  for (const char* section : {"vehicle", "controllers", "tank", "physics"}) {
    Json doc = defaults;
    const fs::path file = fs::path(kConfigDir) / (std::string(section) + ".json");
    ASSERT_TRUE(fs::exists(file)) << file;
    io::merge_checked(doc[section], ReadJsonFile(file), file.string(), section);
    EXPECT_EQ(doc[section].dump(), defaults[section].dump()) << section;
  }
}

TEST(ShippedConfig, ResolvedPaperConfigDiffersFromDefaultsOnlyInStartPosition) {
  Json loaded = io::to_json(io::load_config(Request("paper-table4")));
  Json defaults = io::to_json(Config{});
  EXPECT_NE(loaded.dump(), defaults.dump());  // the start position moves to x = -12
  loaded["scenario"]["initial"]["position"] = defaults["scenario"]["initial"]["position"];
  EXPECT_EQ(loaded.dump(), defaults.dump());
}

// ---------------------------------------------------------------------------------------------
// Round trip

Config NonDefaultConfig() {
  Config c;
  c.controller = ControllerKind::kAdaptive;
  c.vehicle.mass_kg = 12.5;
  c.vehicle.inertia_kgm2 = Vec3(0.3, 0.4, 0.5);
  c.controllers.rate_hz = 500.0;
  c.controllers.pid.kp = Vec3(1.5, 2.5, 3.5);
  c.controllers.pid.error_frame = ErrorFrame::kNed;
  c.controllers.adaptive.regressor = Regressor::kDesired;
  c.controllers.adaptive.theta0 = (Vec6() << 0.1, 0.2, 0.3, 0.4, 0.5, 0.3).finished();
  c.tank.size_m = Vec3(6, 5, 4);
  c.tank.contact.friction = 0.7;
  c.physics.dt_s = 0.0005;
  c.physics.contacts = false;
  c.scenario.name = "round-trip";
  c.scenario.duration_s = 12.0;
  c.scenario.schedule = {{0, 0.2, 1, 2, 3}, {4, 0.3, -5, 30, -170}};
  c.scenario.smoothing = {true, 0.75};
  c.scenario.initial.euler_deg = Vec3(10, -20, 30);
  return c;
}

TEST(ConfigRoundTrip, FromJsonOfToJsonGivesBackEveryField) {
  const Config c = NonDefaultConfig();
  const Config back = io::config_from_json(io::to_json(c));
  EXPECT_EQ(back.controller, ControllerKind::kAdaptive);
  EXPECT_DOUBLE_EQ(back.vehicle.mass_kg, 12.5);
  ExpectVec3(back.vehicle.inertia_kgm2, 0.3, 0.4, 0.5);
  EXPECT_DOUBLE_EQ(back.controllers.rate_hz, 500.0);
  ExpectVec3(back.controllers.pid.kp, 1.5, 2.5, 3.5);
  EXPECT_EQ(back.controllers.pid.error_frame, ErrorFrame::kNed);
  EXPECT_EQ(back.controllers.adaptive.regressor, Regressor::kDesired);
  for (int i = 0; i < 6; ++i)
    EXPECT_DOUBLE_EQ(back.controllers.adaptive.theta0[i], c.controllers.adaptive.theta0[i]);
  ExpectVec3(back.tank.size_m, 6, 5, 4);
  EXPECT_DOUBLE_EQ(back.tank.contact.friction, 0.7);
  EXPECT_DOUBLE_EQ(back.physics.dt_s, 0.0005);
  EXPECT_FALSE(back.physics.contacts);
  EXPECT_EQ(back.control_ratio(), 4);  // 500 Hz over 0.5 ms steps
  EXPECT_EQ(back.scenario.name, "round-trip");
  EXPECT_DOUBLE_EQ(back.scenario.duration_s, 12.0);
  ASSERT_EQ(back.scenario.schedule.size(), 2u);
  EXPECT_DOUBLE_EQ(back.scenario.schedule[1].t_s, 4.0);
  EXPECT_DOUBLE_EQ(back.scenario.schedule[1].theta_deg, 30.0);
  EXPECT_DOUBLE_EQ(back.scenario.schedule[1].psi_deg, -170.0);
  EXPECT_TRUE(back.scenario.smoothing.enabled);
  EXPECT_DOUBLE_EQ(back.scenario.smoothing.duration_s, 0.75);
  ExpectVec3(back.scenario.initial.euler_deg, 10, -20, 30);
}

TEST(ConfigRoundTrip, ToJsonIsStable) {
  const Config c = NonDefaultConfig();
  const std::string once = io::to_json(c).dump();
  EXPECT_EQ(io::to_json(c).dump(), once);
  // A second trip through the reader must not change a byte (no float reformatting, no order
  // change), or the resolved config in a results file could not be fed back in.
  EXPECT_EQ(io::to_json(io::config_from_json(io::to_json(c))).dump(), once);
  // Keys come in schema order, so diffs of two results files line up.
  const Json j = io::to_json(c);
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"controller", "vehicle", "controllers", "tank",
                                             "physics", "plant", "scenario"}));
  EXPECT_EQ(j["controllers"]["pid"]["error_frame"], "ned");
  EXPECT_EQ(j["controller"], "adaptive");
}

TEST(ConfigRoundTrip, ResolvedJsonOfLoadFeedsBackIntoConfigFromJson) {
  const Json resolved = io::load_config_json(Request("tank-bump"));
  const Config c = io::config_from_json(resolved);
  EXPECT_EQ(io::to_json(c).dump(), io::to_json(io::config_from_json(io::to_json(c))).dump());
  ExpectVec3(c.tank.size_m, 4, 3, 2.5);
}

// ---------------------------------------------------------------------------------------------
// --set

TEST(ConfigSet, NestedPathReachesTheField) {
  const Config c = io::load_config(Request("paper-table4", {"physics.dt=0.0005"}));
  EXPECT_DOUBLE_EQ(c.physics.dt_s, 0.0005);
  EXPECT_EQ(c.control_ratio(), 2);  // rate_hz stays 1000
  const Config d =
      io::load_config(Request("paper-table4", {"tank.contact.stiffness=12345.5"}));
  EXPECT_DOUBLE_EQ(d.tank.contact.stiffness_Npm, 12345.5);
}

TEST(ConfigSet, ArrayIndexChangesOneRowOnly) {
  const Config c = io::load_config(Request("paper-table4", {"scenario.schedule.2.theta_deg=30"}));
  ASSERT_EQ(c.scenario.schedule.size(), 10u);
  EXPECT_DOUBLE_EQ(c.scenario.schedule[2].theta_deg, 30.0);
  EXPECT_DOUBLE_EQ(c.scenario.schedule[2].psi_deg, 30.0);   // same row, untouched
  EXPECT_DOUBLE_EQ(c.scenario.schedule[1].theta_deg, -20.0);
  EXPECT_DOUBLE_EQ(c.scenario.schedule[3].theta_deg, -10.0);
  const Config v = io::load_config(Request("paper-table4", {"vehicle.inertia.1=0.5"}));
  ExpectVec3(v.vehicle.inertia_kgm2, 0.2568, 0.5, 0.3716);
}

TEST(ConfigSet, BareWordIsTakenAsString) {
  const Config bare = io::load_config(Request("paper-table4", {"controllers.pid.error_frame=ned"}));
  EXPECT_EQ(bare.controllers.pid.error_frame, ErrorFrame::kNed);
  const Config quoted =
      io::load_config(Request("paper-table4", {"controllers.adaptive.regressor=\"desired\""}));
  EXPECT_EQ(quoted.controllers.adaptive.regressor, Regressor::kDesired);
  const Config ctl = io::load_config(Request("paper-table4", {"controller=adaptive"}));
  EXPECT_EQ(ctl.controller, ControllerKind::kAdaptive);
}

TEST(ConfigSet, WholeArrayAndWholeObjectReplace) {
  const Config c = io::load_config(Request("paper-table4", {"controllers.pid.kp=[1,2,3]"}));
  ExpectVec3(c.controllers.pid.kp, 1, 2, 3);
  ExpectVec3(c.controllers.pid.kd, 35, 35, 25);
  const Config s = io::load_config(
      Request("paper-table4", {R"(scenario.schedule=[{"t":0,"theta_deg":10},{"t":2,"psi_deg":-90}])"}));
  ASSERT_EQ(s.scenario.schedule.size(), 2u);
  EXPECT_DOUBLE_EQ(s.scenario.schedule[0].theta_deg, 10.0);
  EXPECT_DOUBLE_EQ(s.scenario.schedule[1].t_s, 2.0);
  EXPECT_DOUBLE_EQ(s.scenario.schedule[1].psi_deg, -90.0);
  EXPECT_DOUBLE_EQ(s.scenario.schedule[1].u_mps, 0.0);  // a row's missing keys take defaults
}

TEST(ConfigSet, SetsApplyInOrderAndAfterTheScenarioFile) {
  const Config c = io::load_config(
      Request("tank-bump", {"physics.dt=0.002", "physics.dt=0.0005", "tank.size=[5,4,3]"}));
  EXPECT_DOUBLE_EQ(c.physics.dt_s, 0.0005);
  ExpectVec3(c.tank.size_m, 5, 4, 3);  // tank-bump.json says 4 x 3 x 2.5; --set wins
}

TEST(ConfigSet, ApplySetEditsTheDocument) {
  Json doc = io::to_json(Config{});
  io::apply_set(doc, "physics.max_rate=42");
  io::apply_set(doc, "scenario.schedule.0.u=0.25");
  EXPECT_DOUBLE_EQ(doc["physics"]["max_rate"].get<double>(), 42.0);
  EXPECT_DOUBLE_EQ(doc["scenario"]["schedule"][0]["u"].get<double>(), 0.25);
  // A value containing '=' keeps everything after the first one.
  io::apply_set(doc, "scenario.name=a=b");
  EXPECT_EQ(doc["scenario"]["name"], "a=b");
}

// ---------------------------------------------------------------------------------------------
// I-hat and Theta_max follow the vehicle unless the config sets them (MODEL.md)

Vec6 ThetaMaxOf(const Vec3& I, const Vec3& a) {
  return 4.0 * (Vec6() << I.x(), a.x(), I.y(), a.y(), I.z(), a.z()).finished();
}

void ExpectVec6Eq(const Vec6& v, const Vec6& expected) {
  for (int i = 0; i < 6; ++i) EXPECT_EQ(v[i], expected[i]) << i;
}

// The numbers config/controllers.json used to carry: 4 x the paper vehicle's Theta is them to the
// last bit (x 4 is exact in binary), so the paper run is unchanged.
TEST(ConfigVehicleDefaults, PaperVehicleGivesTheShippedNumbers) {
  const Vec6 shipped = (Vec6() << 1.0272, 1.16, 1.5364, 2.124, 1.4864, 1.38).finished();
  ExpectVec6Eq(theta_max_of(VehicleConfig{}), shipped);
  const Config c = io::load_config(Request());
  ExpectVec6Eq(c.controllers.adaptive.theta_max, shipped);
  EXPECT_EQ(c.controllers.pid.inertia_estimate_kgm2, Vec3(0.2568, 0.3841, 0.3716));
  EXPECT_EQ(c.controllers.pid.inertia_estimate_from, ValueSource::kVehicle);
  EXPECT_EQ(c.controllers.adaptive.theta_max_from, ValueSource::kVehicle);
}

TEST(ConfigVehicleDefaults, SetVehicleMovesIHatAndThetaMaxWhenTheyAreNotSet) {
  const Vec3 I(0.5, 0.6, 0.7), a(0.1, 0.2, 0.3);
  const Config c =
      io::load_config(Request("paper-table4", {"vehicle.inertia=[0.5,0.6,0.7]",
                                               "vehicle.damping_quadratic=[0.1,0.2,0.3]"}));
  EXPECT_EQ(c.controllers.pid.inertia_estimate_kgm2, I);
  ExpectVec6Eq(c.controllers.adaptive.theta_max, ThetaMaxOf(I, a));
  // The resolved config says so, with the numbers that run.
  const Json j = io::to_json(c);
  EXPECT_EQ(j["controllers"]["pid"]["inertia_estimate_from"], "vehicle");
  EXPECT_EQ(j["controllers"]["pid"]["inertia_estimate"], Json::parse("[0.5,0.6,0.7]"));
  EXPECT_EQ(j["controllers"]["adaptive"]["theta_max_from"], "vehicle");
  EXPECT_EQ(j["controllers"]["adaptive"]["theta_max"], Json::parse("[2.0,0.4,2.4,0.8,2.8,1.2]"));
}

TEST(ConfigVehicleDefaults, SetVehicleLeavesThemAloneWhenTheyAreSet) {
  const Vec3 I_hat(0.3, 0.3, 0.3);
  const Vec6 theta_max = (Vec6() << 1, 1, 2, 2, 3, 3).finished();
  // Either order: set explicitly, then the vehicle changes, or the other way round.
  for (const auto& sets :
       {std::vector<std::string>{"controllers.pid.inertia_estimate=[0.3,0.3,0.3]",
                                 "controllers.adaptive.theta_max=[1,1,2,2,3,3]",
                                 "vehicle.inertia=[0.5,0.6,0.7]"},
        std::vector<std::string>{"vehicle.inertia=[0.5,0.6,0.7]",
                                 "controllers.pid.inertia_estimate=[0.3,0.3,0.3]",
                                 "controllers.adaptive.theta_max=[1,1,2,2,3,3]"}}) {
    const Config c = io::load_config(Request("paper-table4", sets));
    EXPECT_EQ(c.vehicle.inertia_kgm2, Vec3(0.5, 0.6, 0.7));
    EXPECT_EQ(c.controllers.pid.inertia_estimate_kgm2, I_hat) << sets.front();
    EXPECT_EQ(c.controllers.pid.inertia_estimate_from, ValueSource::kExplicit);
    ExpectVec6Eq(c.controllers.adaptive.theta_max, theta_max);
    EXPECT_EQ(c.controllers.adaptive.theta_max_from, ValueSource::kExplicit);
    const Json j = io::to_json(c);
    EXPECT_EQ(j["controllers"]["pid"]["inertia_estimate_from"], "explicit");
    EXPECT_EQ(j["controllers"]["adaptive"]["theta_max_from"], "explicit");
  }
  // One component is a setting too; the others keep the vehicle's values of that moment.
  const Config one = io::load_config(Request(
      "paper-table4", {"controllers.pid.inertia_estimate.1=0.9", "vehicle.inertia=[0.5,0.6,0.7]"}));
  EXPECT_EQ(one.controllers.pid.inertia_estimate_kgm2, Vec3(0.2568, 0.9, 0.3716));
  EXPECT_EQ(one.controllers.pid.inertia_estimate_from, ValueSource::kExplicit);
  ExpectVec6Eq(one.controllers.adaptive.theta_max,
               ThetaMaxOf(Vec3(0.5, 0.6, 0.7), VehicleConfig{}.damping_quadratic_Nms2));
  // Pinned at the vehicle's values without numbers; back to following with "vehicle".
  const Config pinned =
      io::load_config(Request("paper-table4", {"controllers.pid.inertia_estimate_from=explicit",
                                               "vehicle.inertia=[0.5,0.6,0.7]"}));
  EXPECT_EQ(pinned.controllers.pid.inertia_estimate_kgm2, Vec3(0.2568, 0.3841, 0.3716));
  const Config back =
      io::load_config(Request("paper-table4", {"controllers.pid.inertia_estimate=[0.3,0.3,0.3]",
                                               "vehicle.inertia=[0.5,0.6,0.7]",
                                               "controllers.pid.inertia_estimate_from=vehicle"}));
  EXPECT_EQ(back.controllers.pid.inertia_estimate_kgm2, Vec3(0.5, 0.6, 0.7));
  EXPECT_EQ(back.controllers.pid.inertia_estimate_from, ValueSource::kVehicle);
}

// The document stays in step at every --set, so what a sweep reads as the base of a relative
// draw on controllers.pid.inertia_estimate is the I-hat that runs.
TEST(ConfigVehicleDefaults, ApplySetKeepsTheDocumentInStep) {
  Json doc = io::load_config_json(Request());
  io::apply_set(doc, "vehicle.inertia=[1,2,3]");
  EXPECT_EQ(doc["controllers"]["pid"]["inertia_estimate"], Json::parse("[1.0,2.0,3.0]"));
  EXPECT_EQ(doc["controllers"]["adaptive"]["theta_max"][4], 12.0);
  io::apply_set(doc, "controllers.pid.inertia_estimate=[0.5,0.5,0.5]");
  EXPECT_EQ(doc["controllers"]["pid"]["inertia_estimate_from"], "explicit");
  io::apply_set(doc, "vehicle.inertia=[4,5,6]");
  EXPECT_EQ(doc["controllers"]["pid"]["inertia_estimate"], Json::parse("[0.5,0.5,0.5]"));
  EXPECT_EQ(doc["controllers"]["adaptive"]["theta_max"][4], 24.0);
  // A vehicle the reader will refuse leaves the followers as they were.
  io::apply_set(doc, "vehicle.inertia=[-1,5,6]");
  EXPECT_EQ(doc["controllers"]["adaptive"]["theta_max"][4], 24.0);
}

class ConfigVehicleDefaultsFiles : public TempDirTest {};

TEST_F(ConfigVehicleDefaultsFiles, ResolvedConfigRoundTripsAndFeedsBack) {
  const Config follows =
      io::load_config(Request("paper-table4", {"vehicle.inertia=[0.5,0.6,0.7]"}));
  const Config pinned =
      io::load_config(Request("paper-table4", {"vehicle.inertia=[0.5,0.6,0.7]",
                                               "controllers.pid.inertia_estimate=[0.3,0.3,0.3]",
                                               "controllers.adaptive.theta_max_from=explicit"}));
  for (const Config* c : {&follows, &pinned}) {
    const Json j = io::to_json(*c);
    const Config back = io::config_from_json(j);
    EXPECT_EQ(back.controllers.pid.inertia_estimate_kgm2, c->controllers.pid.inertia_estimate_kgm2);
    EXPECT_EQ(back.controllers.pid.inertia_estimate_from, c->controllers.pid.inertia_estimate_from);
    ExpectVec6Eq(back.controllers.adaptive.theta_max, c->controllers.adaptive.theta_max);
    EXPECT_EQ(back.controllers.adaptive.theta_max_from, c->controllers.adaptive.theta_max_from);
    EXPECT_EQ(io::to_json(back).dump(), j.dump());
  }
  // Fed back in as a scenario file, then the vehicle changes: what followed follows, what was
  // set stays.
  const std::string f = Write("follows.json", io::to_json(follows).dump());
  const std::string p = Write("pinned.json", io::to_json(pinned).dump());
  const Config f2 = io::load_config(Request(f, {"vehicle.inertia=[1,1,1]"}));
  EXPECT_EQ(f2.controllers.pid.inertia_estimate_kgm2, Vec3(1, 1, 1));
  ExpectVec6Eq(f2.controllers.adaptive.theta_max,
               ThetaMaxOf(Vec3(1, 1, 1), VehicleConfig{}.damping_quadratic_Nms2));
  const Config p2 = io::load_config(Request(p, {"vehicle.inertia=[1,1,1]"}));
  EXPECT_EQ(p2.controllers.pid.inertia_estimate_kgm2, Vec3(0.3, 0.3, 0.3));
  ExpectVec6Eq(p2.controllers.adaptive.theta_max,
               ThetaMaxOf(Vec3(0.5, 0.6, 0.7), VehicleConfig{}.damping_quadratic_Nms2));
}

TEST_F(ConfigVehicleDefaultsFiles, NumbersInAFileAreASetting) {
  // A controllers.json or scenario that gives the numbers (as controllers.json once did) sets them.
  const std::string file =
      Write("pin.json", R"({"controllers": {"pid": {"inertia_estimate": [0.3, 0.3, 0.3]}},
      "vehicle": {"inertia": [0.5, 0.6, 0.7]}})");
  const Config c = io::load_config(Request(file));
  EXPECT_EQ(c.controllers.pid.inertia_estimate_kgm2, Vec3(0.3, 0.3, 0.3));
  EXPECT_EQ(c.controllers.pid.inertia_estimate_from, ValueSource::kExplicit);
  EXPECT_EQ(c.controllers.adaptive.theta_max_from, ValueSource::kVehicle);
  // config_from_json reads a document without the "_from" keys (an older resolved config) alike.
  Json old = io::to_json(c);
  old["controllers"]["pid"].erase("inertia_estimate_from");
  old["controllers"]["adaptive"].erase("theta_max_from");
  const Config from_old = io::config_from_json(old);
  EXPECT_EQ(from_old.controllers.pid.inertia_estimate_from, ValueSource::kExplicit);
  EXPECT_EQ(from_old.controllers.adaptive.theta_max_from, ValueSource::kExplicit);
  ExpectVec6Eq(from_old.controllers.adaptive.theta_max, c.controllers.adaptive.theta_max);
}

TEST(ConfigVehicleDefaults, VehicleWithOtherNumbersIsRefused) {
  // "vehicle" and numbers that are not the vehicle's: a hand edit of a resolved config, say.
  Json doc = io::to_json(io::load_config(Request()));
  doc["controllers"]["pid"]["inertia_estimate"] = Json::parse("[0.3, 0.3, 0.3]");
  ExpectConfigError([&] { io::config_from_json(doc); }, "controllers.pid.inertia_estimate",
                    {"[0.3,0.3,0.3]", "differs from vehicle.inertia", "[0.2568,0.3841,0.3716]",
                     "controllers.pid.inertia_estimate_from = explicit"});
  Json both = io::load_config_json(Request());
  io::apply_set(
      both, R"(controllers.adaptive={"theta_max": [1,1,1,1,1,1], "theta_max_from": "vehicle"})");
  ExpectConfigError([&] { io::config_from_json(both); }, "controllers.adaptive.theta_max",
                    {"differs from 4 x (vehicle.inertia, vehicle.damping_quadratic)"});
  ExpectSetError({"controllers.pid.inertia_estimate_from=vehicl"},
                 "controllers.pid.inertia_estimate_from", {"\"vehicl\"", "vehicle, explicit"});
}

// A Config built in code: the resolved config says what runs; apply_vehicle_defaults follows.
TEST(ConfigVehicleDefaults, ConfigBuiltInCode) {
  Config c;
  c.vehicle.inertia_kgm2 = Vec3(0.5, 0.6, 0.7);
  EXPECT_EQ(io::to_json(c)["controllers"]["pid"]["inertia_estimate_from"], "explicit");
  EXPECT_EQ(io::config_from_json(io::to_json(c)).controllers.pid.inertia_estimate_kgm2,
            Vec3(0.2568, 0.3841, 0.3716));
  apply_vehicle_defaults(c);
  EXPECT_EQ(c.controllers.pid.inertia_estimate_kgm2, Vec3(0.5, 0.6, 0.7));
  EXPECT_EQ(io::to_json(c)["controllers"]["pid"]["inertia_estimate_from"], "vehicle");
}

// The gains API (a live set_gains): new numbers are the caller's own, the same ones change nothing.
TEST(ConfigVehicleDefaults, GainObjectsKeepTheirShape) {
  const PidGains base;
  const Json api = io::to_json(base);
  EXPECT_FALSE(api.contains("inertia_estimate_from")) << "the gains API's object is unchanged";
  EXPECT_FALSE(io::to_json(AdaptiveGains{}).contains("theta_max_from"));
  EXPECT_EQ(io::pid_gains_from_json(api, base, "gains").inertia_estimate_from,
            ValueSource::kVehicle);
  EXPECT_EQ(
      io::pid_gains_from_json(Json::parse(R"({"inertia_estimate": [1, 1, 1]})"), base, "gains")
          .inertia_estimate_from,
      ValueSource::kExplicit);
  EXPECT_EQ(io::adaptive_gains_from_json(Json::parse(R"({"theta_max": [9, 9, 9, 9, 9, 9]})"),
                                         AdaptiveGains{}, "gains")
                .theta_max_from,
            ValueSource::kExplicit);
}

// ---------------------------------------------------------------------------------------------
// Bad input: each class gives a ConfigError naming field, value and valid range, on one line.

TEST(ConfigErrors, UnknownKeyViaSetSuggestsNearest) {
  ExpectSetError({"controllers.pid.kpp=1"}, "controllers.pid.kpp",
                 {"unknown key controllers.pid.kpp", "--set", "did you mean controllers.pid.kp?"});
  ExpectSetError({"controlers.pid.kp=[1,2,3]"}, "controlers",
                 {"unknown key controlers", "did you mean controllers?"});
}

TEST(ConfigErrors, UnknownKeyFarFromAnyListsValidKeys) {
  ExpectSetError({"physics.zzzzzzzzzzzz=1"}, "physics.zzzzzzzzzzzz",
                 {"unknown key physics.zzzzzzzzzzzz", "valid keys:", "dt", "max_rate"});
}

TEST(ConfigErrors, WrongTypeNamesExpectedType) {
  ExpectSetError({"physics.dt=\"fast\""}, "physics.dt",
                 {"physics.dt", "\"fast\"", "is not a number", "[1e-06, 0.01] s"});
  ExpectSetError({"physics.dt=fast"}, "physics.dt", {"\"fast\"", "is not a number"});
  ExpectSetError({"physics.contacts=1"}, "physics.contacts",
                 {"physics.contacts = 1", "is not a boolean", "true, false"});
  ExpectSetError({"vehicle.inertia=0.3"}, "vehicle.inertia",
                 {"vehicle.inertia = 0.3", "is not an array of 3 numbers", "(0, 10000] kg m^2"});
  ExpectSetError({"controllers.pid.error_frame=nedd"}, "controllers.pid.error_frame",
                 {"\"nedd\"", "body, ned"});
  ExpectSetError({"controller=pi"}, "controller", {"\"pi\"", "pid, adaptive"});
}

TEST(ConfigErrors, NonFiniteNumbers) {
  ExpectSetError({"physics.dt=NaN"}, "physics.dt",
                 {"physics.dt = NaN", "not a finite number", "[1e-06, 0.01] s"});
  ExpectSetError({"physics.dt=inf"}, "physics.dt",
                 {"physics.dt = inf", "not a finite number", "[1e-06, 0.01] s"});
  ExpectSetError({"vehicle.mass=-Infinity"}, "vehicle.mass",
                 {"-Infinity", "not a finite number", "(0, 10000] kg"});
  ExpectSetError({"vehicle.inertia=[0.2,\"nan\",0.3]"}, "vehicle.inertia[1]",
                 {"nan", "not a finite number"});
}

TEST(ConfigErrors, OutOfRange) {
  ExpectSetError({"vehicle.inertia=[-1,0.3,0.3]"}, "vehicle.inertia[0]",
                 {"vehicle.inertia[0] = -1", "out of range", "(0, 10000] kg m^2"});
  ExpectSetError({"physics.dt=0"}, "physics.dt",
                 {"physics.dt = 0", "out of range", "[1e-06, 0.01] s"});
  ExpectSetError({"physics.dt=-0.001"}, "physics.dt",
                 {"physics.dt = -0.001", "out of range", "[1e-06, 0.01] s"});
  ExpectSetError({"controllers.pid.kp=[1,-2,3]"}, "controllers.pid.kp[1]",
                 {"= -2", "[0, 100000] 1/s^2"});
}

TEST(ConfigErrors, UnsortedSchedule) {
  ExpectSetError({R"(scenario.schedule=[{"t":0},{"t":10},{"t":5}])"}, "scenario.schedule[2].t",
                 {"scenario.schedule[2].t = 5", "previous row (10 s)", "strictly increasing"});
  // Two rows at the same time are not sorted either.
  ExpectSetError({"scenario.schedule.2.t=5"}, "scenario.schedule[2].t",
                 {"= 5", "previous row (5 s)"});
}

TEST(ConfigErrors, FirstRowNotAtZero) {
  ExpectSetError({"scenario.schedule.0.t=1"}, "scenario.schedule[0].t",
                 {"scenario.schedule[0].t = 1", "must be 0"});
}

TEST(ConfigErrors, PitchBeyondNinetyDegrees) {
  ExpectSetError({"scenario.schedule.3.theta_deg=95"}, "scenario.schedule[3].theta_deg",
                 {"scenario.schedule[3].theta_deg = 95", "out of range", "[-90, 90] deg"});
  ExpectSetError({"scenario.initial.euler_deg=[0,-91,0]"}, "scenario.initial.euler_deg[1]",
                 {"scenario.initial.euler_deg[1] = -91", "[-90, 90] deg"});
  // +-90 itself is allowed (the singular pitch is a valid attitude, only Euler display suffers).
  EXPECT_NO_THROW(io::load_config(Request("paper-table4", {"scenario.schedule.3.theta_deg=90"})));
}

TEST(ConfigErrors, RateNotWholeMultipleOfDt) {
  ExpectSetError({"controllers.rate_hz=300"}, "controllers.rate_hz",
                 {"controllers.rate_hz = 300", "not a whole multiple of physics.dt = 0.001 s",
                  "at most 1000 Hz"});
  // Faster than the physics step is impossible too.
  ExpectSetError({"controllers.rate_hz=2000"}, "controllers.rate_hz", {"= 2000"});
  EXPECT_EQ(io::load_config(Request("paper-table4", {"controllers.rate_hz=250"})).control_ratio(),
            4);
}

TEST(ConfigErrors, Theta0AboveThetaMax) {
  ExpectSetError({"controllers.adaptive.theta0=[2,0,0,0,0,0]"}, "controllers.adaptive.theta0[0]",
                 {"controllers.adaptive.theta0[0] = 2", "above theta_max", "[0, 1.0272]"});
}

TEST(ConfigErrors, VehicleStartsOutsideTank) {
  // Half the 30 m tank minus half the 0.525 m box: 14.7375 m.
  ExpectSetError({"scenario.initial.position=[-20,0,0]"}, "scenario.initial.position[0]",
                 {"scenario.initial.position[0] = -20", "outside the tank",
                  "[-14.7375, 14.7375] m"});
  ExpectConfigError(
      [] { io::load_config(Request("tank-bump", {"scenario.initial.position=[0,0,1.1]"})); },
      "scenario.initial.position[2]", {"= 1.1", "[-1.0525, 1.0525] m"});
}

TEST(ConfigErrors, SmoothingLongerThanSegment) {
  ExpectSetError({"scenario.smoothing.enabled=true", "scenario.smoothing.duration=6"},
                 "scenario.smoothing.duration",
                 {"scenario.smoothing.duration = 6", "longer than segment 0", "(0, 5] s"});
  EXPECT_NO_THROW(io::load_config(Request(
      "paper-table4", {"scenario.smoothing.enabled=true", "scenario.smoothing.duration=5"})));
}

TEST(ConfigErrors, DurationBeforeLastRow) {
  ExpectSetError({"scenario.duration=45"}, "scenario.duration", {"= 45", "> 45 s"});
}

TEST(ConfigErrors, SetWithoutEqualsOrBadIndex) {
  ExpectSetError({"physics.dt"}, "--set", {"physics.dt", "PATH=VALUE"});
  ExpectSetError({"scenario.schedule.12.t=1"}, "scenario.schedule[12]", {"0 to 9"});
}

TEST(ConfigErrors, UnknownScenarioListsAvailable) {
  ExpectConfigError([] { io::load_config(Request("paper-table5")); }, "--scenario",
                    {"--scenario paper-table5 not found", "disturbance-pulses, paper-table4, pool-realistic, tank-bump"});
}

TEST(ConfigErrors, ValidateRejectsHandBuiltConfig) {
  EXPECT_NO_THROW(io::validate(Config{}));
  Config c;
  c.scenario.schedule[4].t_s = 15.0;
  ExpectConfigError([&] { io::validate(c); }, "scenario.schedule[4].t",
                    {"= 15", "previous row (15 s)"});
  Config d;
  d.scenario.initial.euler_deg = Vec3(0, 90.5, 0);
  ExpectConfigError([&] { io::validate(d); }, "scenario.initial.euler_deg[1]", {"= 90.5"});
}

class ConfigFileErrors : public TempDirTest {};

TEST_F(ConfigFileErrors, TypoInsideScenarioRowSuggestsNearest) {
  const std::string file = Write("typo-row.json", R"({"scenario": {"schedule": [
      {"t": 0, "theta_deg": 0}, {"t": 5, "theta_dge": 10}]}})");
  ExpectConfigError([&] { io::load_config(Request(file)); }, "scenario.schedule[1].theta_dge",
                    {"unknown key scenario.schedule[1].theta_dge",
                     "did you mean scenario.schedule[1].theta_deg?"});
}

TEST_F(ConfigFileErrors, TypoInScenarioSectionNamesTheFile) {
  const std::string file = Write("typo.json", R"({"scenario": {"duraton": 20}})");
  ExpectConfigError([&] { io::load_config(Request(file)); }, "scenario.duraton",
                    {"unknown key scenario.duraton", file, "did you mean scenario.duration?"});
  const std::string top = Write("typo-top.json", R"({"tnak": {"size": [1, 1, 1]}})");
  ExpectConfigError([&] { io::load_config(Request(top)); }, "tnak",
                    {"unknown key tnak", "did you mean tank?"});
}

TEST_F(ConfigFileErrors, WrongTypeInFile) {
  const std::string file = Write("type.json", R"({"physics": {"dt": "0.001"}})");
  ExpectConfigError([&] { io::load_config(Request(file)); }, "physics.dt",
                    {"physics.dt = \"0.001\"", "is not a number", "[1e-06, 0.01] s"});
}

TEST_F(ConfigFileErrors, NotValidJson) {
  const std::string file = Write("broken.json", "{\"scenario\": {\"duration\": 20,}\n}\n");
  ExpectConfigError([&] { io::load_config(Request(file)); }, file,
                    {file, "is not valid JSON", "line 1"});
  const std::string empty = Write("empty.json", "");
  ExpectConfigError([&] { io::load_config(Request(empty)); }, empty, {"is not valid JSON"});
}

// Issue 10: every JSON the project reads goes through one depth-limited parser.
TEST_F(ConfigFileErrors, DeepNestingAndDuplicateKeysInAFile) {
  const std::string deep = Write("deep.json", std::string(100000, '[') + std::string(100000, ']'));
  ExpectConfigError([&] { io::load_config(Request(deep)); }, deep,
                    {deep, "is not valid JSON", "deeper than 64 levels"});
  const std::string dup = Write("dup.json", R"({"physics": {"dt": 0.001, "dt": 0.002}})");
  ExpectConfigError([&] { io::load_config(Request(dup)); }, dup, {"the key \"dt\" appears twice"});
  ExpectConfigError([&] { io::load_config(Request(Write("ok.json", "{}"), {"physics.dt=" + std::string(70, '[') + std::string(70, ']')})); },
                    "physics.dt", {"--set physics.dt=...", "deeper than 64 levels"});
}

TEST_F(ConfigFileErrors, TopLevelNotAnObject) {
  const std::string file = Write("array.json", "[1, 2, 3]");
  ExpectConfigError([&] { io::load_config(Request(file)); }, file, {"[1,2,3]", "not an object"});
}

TEST_F(ConfigFileErrors, ValidScenarioFileLoadsAndNamesItselfAfterFile) {
  const std::string file = Write("short-hop.json", R"({"scenario": {"duration": 8,
      "schedule": [{"t": 0, "u": 0.1}, {"t": 3, "theta_deg": 25, "psi_deg": -60}]}})");
  const Config c = io::load_config(Request(file));
  EXPECT_EQ(c.scenario.name, "short-hop");
  EXPECT_DOUBLE_EQ(c.scenario.duration_s, 8.0);
  ASSERT_EQ(c.scenario.schedule.size(), 2u);
  EXPECT_DOUBLE_EQ(c.scenario.schedule[1].psi_deg, -60.0);
  ExpectVec3(c.controllers.pid.kp, 60, 60, 45);  // section files still apply
}

// ---------------------------------------------------------------------------------------------
// Bad input changes nothing

TEST(ConfigErrors, FailedLoadLeavesNothingBehind) {
  const std::string before = io::to_json(io::load_config(Request())).dump();
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"physics.dt=0.0005", "physics.dt=NaN"},
        std::vector<std::string>{"controllers.pid.kp=[1,2,3]", "controllers.pid.kpp=1"},
        std::vector<std::string>{"scenario.schedule.0.t=1"}}) {
    EXPECT_THROW(io::load_config(Request("paper-table4", sets)), ConfigError);
    EXPECT_EQ(io::to_json(io::load_config(Request())).dump(), before);
  }
  EXPECT_DOUBLE_EQ(io::load_config(Request()).physics.dt_s, 0.001);
  ExpectVec3(io::load_config(Request()).controllers.pid.kp, 60, 60, 45);
}

TEST(ConfigErrors, FailedApplySetLeavesDocumentUnchanged) {
  Json doc = io::to_json(Config{});
  const std::string before = doc.dump();
  EXPECT_THROW(io::apply_set(doc, "controllers.pid.kpp=1"), ConfigError);
  EXPECT_THROW(io::apply_set(doc, "scenario.schedule.10.t=1"), ConfigError);
  EXPECT_THROW(io::apply_set(doc, "nothing"), ConfigError);
  EXPECT_EQ(doc.dump(), before);
}

TEST(ConfigErrors, FailedMergeIsReportedBeforeAnythingIsRead) {
  Json doc = io::to_json(Config{});
  EXPECT_THROW(io::merge_checked(doc, Json::parse(R"({"physics": {"dtt": 1}})"), "patch"),
               ConfigError);
  EXPECT_DOUBLE_EQ(doc["physics"]["dt"].get<double>(), 0.001);
}

// ---------------------------------------------------------------------------------------------
// Regressions: inputs that once escaped as a non-ConfigError or broke the run.

TEST(ConfigErrors, HugeArrayIndexIsConfigError) {
  // std::stoul throws std::out_of_range today, which the CLI turns into exit 1 "error: stoul".
  ExpectSetError({"scenario.schedule.99999999999999999999.t=1"},
                 "scenario.schedule[99999999999999999999]", {"0 to 9"});
}

TEST(ConfigErrors, OverflowingNumberIsConfigError) {
  // nlohmann throws out_of_range.406 for 1e400, which apply_set does not catch.
  ExpectSetError({"physics.dt=1e400"}, "physics.dt", {"1e400", "[1e-06, 0.01] s"});
}

TEST(ConfigErrors, ControlRatioThatOverflowsIntIsRejected) {
  // rate_hz = 1e-300 passes validate(); control_ratio() then overflows to 0 and the simulation
  // divides by it (SIGFPE in `auvtune run`).
  ExpectSetError({"controllers.rate_hz=1e-300"}, "controllers.rate_hz", {"1e-300"});
  // dt = 1e-300 passes too and the step count overflows: the run does 0 steps and exits 0.
  ExpectSetError({"physics.dt=1e-300"}, "physics.dt", {"1e-300"});
}

}  // namespace
}  // namespace auvtune::engine
