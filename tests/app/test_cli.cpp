// End-to-end tests of the `auvtune` binary (issue 2, "Command line"): exit codes, one-line
// messages for bad input, the CSV and JSON a run writes, determinism, divergence and compare.
// Each test runs the real executable through the shell with its own temp folder, so ctest may run
// them in parallel.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kHeader =
    "t,x,y,z,u,v,w,phi,theta,psi,p,q,r,tau_x,tau_y,tau_z,phi_d,theta_d,psi_d,err_deg,contact";
constexpr int kPaperSteps = 50000;  // 50 s at 1 ms

// Single-quotes a word for /bin/sh: --set values carry brackets, quotes and braces.
std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  q += '\'';
  return q;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

struct Outcome {
  int status = -1;   // WEXITSTATUS, or -1 if the process did not exit normally (a signal)
  int raw = 0;       // what std::system returned, for the failure message
  std::string out, err;
};

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "auvtune_cli_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  Outcome Run(const std::vector<std::string>& args) {
    std::string cmd = ShellQuote(AUVTUNE_BINARY);
    // Appended piecewise: GCC 12 warns (-Wrestrict, a false positive) on "literal" + temporary.
    for (const auto& a : args) cmd.append(" ").append(ShellQuote(a));
    const std::string out = Path("stdout.txt"), err = Path("stderr.txt");
    cmd.append(" >").append(ShellQuote(out)).append(" 2>").append(ShellQuote(err));
    Outcome o;
    o.raw = std::system(cmd.c_str());
    o.status = WIFEXITED(o.raw) ? WEXITSTATUS(o.raw) : -1;
    o.out = ReadFile(out);
    o.err = ReadFile(err);
    return o;
  }

  Json ReadJson(const std::string& name) const {
    std::ifstream in(Path(name));
    return Json::parse(in);
  }

  fs::path dir_;
};

// Data rows of a CSV file (header excluded), checking the header on the way.
std::vector<std::string> CsvRows(const std::string& text) {
  std::vector<std::string> lines = Lines(text);
  EXPECT_FALSE(lines.empty());
  if (lines.empty()) return {};
  EXPECT_EQ(lines.front(), kHeader);
  return {lines.begin() + 1, lines.end()};
}

std::vector<std::string> Fields(const std::string& row) {
  std::vector<std::string> f;
  std::istringstream in(row);
  for (std::string cell; std::getline(in, cell, ',');) f.push_back(cell);
  return f;
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2 and one line naming the field, the value and the valid range

struct BadInput {
  const char* name;
  std::vector<std::string> args;   // after the program name
  std::vector<std::string> parts;  // each must appear in the first stderr line
};

void PrintTo(const BadInput& b, std::ostream* os) { *os << b.name; }

const std::vector<BadInput> kConfigErrors = {
    {"UnknownKey", {"run", "--set", "controllers.pid.kpp=1"},
     {"unknown key controllers.pid.kpp", "did you mean controllers.pid.kp?"}},
    {"WrongType", {"run", "--set", "physics.dt=\"fast\""},
     {"physics.dt", "\"fast\"", "not a number", "[1e-06, 0.01] s"}},
    {"NaN", {"run", "--set", "physics.dt=NaN"},
     {"physics.dt", "NaN", "not a finite number", "[1e-06, 0.01] s"}},
    {"Inf", {"run", "--set", "physics.dt=inf"},
     {"physics.dt", "inf", "not a finite number", "[1e-06, 0.01] s"}},
    {"NegativeInertia", {"run", "--set", "vehicle.inertia=[-1,0.3,0.3]"},
     {"vehicle.inertia[0]", "-1", "(0, 10000] kg m^2"}},
    {"ZeroDt", {"run", "--set", "physics.dt=0"}, {"physics.dt = 0", "[1e-06, 0.01] s"}},
    {"NegativeDt", {"run", "--set", "physics.dt=-0.001"}, {"physics.dt = -0.001", "[1e-06, 0.01] s"}},
    {"UnsortedSchedule", {"run", "--set", R"(scenario.schedule=[{"t":0},{"t":10},{"t":5}])"},
     {"scenario.schedule[2].t", "5", "previous row (10 s)", "strictly increasing"}},
    {"FirstRowNotZero", {"run", "--set", "scenario.schedule.0.t=1"},
     {"scenario.schedule[0].t", "1", "must be 0"}},
    {"RowPitch", {"run", "--set", "scenario.schedule.2.theta_deg=95"},
     {"scenario.schedule[2].theta_deg", "95", "[-90, 90] deg"}},
    {"InitialPitch", {"run", "--set", "scenario.initial.euler_deg=[0,95,0]"},
     {"scenario.initial.euler_deg[1]", "95", "[-90, 90] deg"}},
    {"RateNotMultiple", {"run", "--set", "controllers.rate_hz=300"},
     {"controllers.rate_hz", "300", "whole multiple of physics.dt", "at most 1000 Hz"}},
    {"Theta0AboveMax", {"run", "--set", "controllers.adaptive.theta0=[2,0,0,0,0,0]"},
     {"controllers.adaptive.theta0[0]", "2", "[0, 1.0272]"}},
    {"OutsideTank", {"run", "--set", "scenario.initial.position=[-20,0,0]"},
     {"scenario.initial.position[0]", "-20", "outside the tank", "[-14.7375, 14.7375] m"}},
    {"OutsideSmallTank",
     {"run", "--scenario", "tank-bump", "--set", "scenario.initial.position=[-1.9,0,0]"},
     {"scenario.initial.position[0]", "-1.9", "[-1.7375, 1.7375] m"}},
    {"SmoothingTooLong",
     {"run", "--set", "scenario.smoothing.enabled=true", "--set", "scenario.smoothing.duration=6"},
     {"scenario.smoothing.duration", "6", "longer than segment 0", "(0, 5] s"}},
    {"UnknownScenario", {"run", "--scenario", "nope"},
     {"--scenario nope not found", "disturbance-pulses, paper-table4, pool-realistic, tank-bump"}},
    {"CompareBadSet", {"compare", "--set", "physics.dt=0"}, {"physics.dt = 0", "[1e-06, 0.01] s"}},
};

class CliConfigError : public CliTest, public ::testing::WithParamInterface<BadInput> {};

TEST_P(CliConfigError, ExitsTwoWithOneLine) {
  // A CSV path rides along: bad input must stop the program before it creates any output.
  std::vector<std::string> args = GetParam().args;
  if (args[0] == "run") args.insert(args.end(), {"--csv", Path("out.csv")});
  const Outcome o = Run(args);
  EXPECT_EQ(o.status, 2) << "raw " << o.raw << ", stderr: " << o.err;
  ASSERT_FALSE(o.err.empty());
  EXPECT_EQ(Lines(o.err).size(), 1u) << o.err;
  EXPECT_EQ(o.err.back(), '\n');
  for (const auto& p : GetParam().parts) EXPECT_NE(o.err.find(p), std::string::npos) << p;
  EXPECT_TRUE(o.out.empty()) << o.out;
  EXPECT_FALSE(fs::exists(Path("out.csv")));
}

INSTANTIATE_TEST_SUITE_P(Classes, CliConfigError, ::testing::ValuesIn(kConfigErrors),
                         [](const auto& info) { return std::string(info.param.name); });

const std::vector<BadInput> kUsageErrors = {
    {"UnknownOption", {"run", "--bogus"}, {"unknown option '--bogus'"}},
    {"UnknownCommand", {"fly"}, {"unknown command 'fly'", "run, compare"}},
    {"UnknownController", {"run", "--controller", "foo"},
     {"--controller foo", "pid, adaptive"}},
    {"EveryZero", {"run", "--every", "0"}, {"--every 0", "[1, 1000000]"}},
    {"EveryNotANumber", {"run", "--every", "10x"}, {"--every 10x", "[1, 1000000]"}},
    {"MissingScenarioValue", {"run", "--scenario"}, {"--scenario needs a value"}},
    {"CompareHasNoCsv", {"compare", "--csv", "x.csv"}, {"unknown option '--csv'"}},
    {"UnwritableCsv", {"run", "--csv", "/nonexistent-auvtune-dir/x.csv"},
     {"--csv", "/nonexistent-auvtune-dir/x.csv", "No such file or directory"}},
    {"UnwritableMcap", {"run", "--mcap", "/nonexistent-auvtune-dir/x.mcap"},
     {"--mcap", "/nonexistent-auvtune-dir/x.mcap", "No such file or directory"}},
    {"UnknownMcapCompression", {"run", "--mcap", "x.mcap", "--mcap-compression", "lz4"},
     {"--mcap-compression lz4", "zstd, none"}},
    {"McapCompressionWithoutMcap", {"run", "--mcap-compression", "none"},
     {"--mcap-compression needs --mcap"}},
};

class CliUsageError : public CliTest, public ::testing::WithParamInterface<BadInput> {};

TEST_P(CliUsageError, ExitsTwoWithOneDiagnosticLine) {
  const Outcome o = Run(GetParam().args);
  EXPECT_EQ(o.status, 2) << "raw " << o.raw << ", stderr: " << o.err;
  const std::vector<std::string> lines = Lines(o.err);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines[0].rfind("usage error: ", 0), 0u) << lines[0];
  for (const auto& p : GetParam().parts) EXPECT_NE(lines[0].find(p), std::string::npos) << p;
  // The diagnostic is one line; anything after it may only be the usage text.
  if (lines.size() > 1) {
    EXPECT_EQ(lines[1], "usage:") << o.err;
  }
  EXPECT_TRUE(o.out.empty()) << o.out;
}

INSTANTIATE_TEST_SUITE_P(Classes, CliUsageError, ::testing::ValuesIn(kUsageErrors),
                         [](const auto& info) { return std::string(info.param.name); });

TEST_F(CliTest, TypoInScenarioFileExitsTwo) {
  const std::string file = Path("typo.json");
  std::ofstream(file) << R"({"scenario": {"schedule": [{"t": 0, "thta_deg": 5}]}})";
  const Outcome o = Run({"run", "--scenario", file});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_EQ(Lines(o.err).size(), 1u) << o.err;
  EXPECT_NE(o.err.find("unknown key scenario.schedule[0].thta_deg"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("did you mean scenario.schedule[0].theta_deg?"), std::string::npos)
      << o.err;
}

TEST_F(CliTest, InvalidJsonFileExitsTwo) {
  const std::string file = Path("broken.json");
  std::ofstream(file) << "{\"scenario\": {\"duration\": }}";
  const Outcome o = Run({"run", "--scenario", file});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_EQ(Lines(o.err).size(), 1u) << o.err;
  EXPECT_NE(o.err.find(file + " is not valid JSON"), std::string::npos) << o.err;
}

TEST_F(CliTest, NoArgumentsPrintsUsageAndExitsTwo) {
  const Outcome o = Run({});
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err.rfind("usage:", 0), 0u) << o.err;
  EXPECT_NE(o.err.find("auvtune run --scenario"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// A run's CSV and JSON

TEST_F(CliTest, PaperRunWritesCsvAndJson) {
  const Outcome o = Run({"run", "--scenario", "paper-table4", "--controller", "pid", "--csv",
                         Path("run.csv"), "--json", Path("run.json")});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_TRUE(o.err.empty()) << o.err;

  const std::vector<std::string> rows = CsvRows(ReadFile(Path("run.csv")));
  ASSERT_EQ(rows.size(), static_cast<size_t>(kPaperSteps));
  const auto first = Fields(rows.front());
  ASSERT_EQ(first.size(), 21u);
  EXPECT_EQ(first[0], "0.000000");
  EXPECT_EQ(first[1], "-12.000000");  // start at x = -12 m
  EXPECT_EQ(first[20], "0");
  EXPECT_EQ(Fields(rows[1])[0], "0.001000");
  EXPECT_EQ(Fields(rows.back())[0], "49.999000");
  for (size_t i : {size_t{0}, size_t{12345}, rows.size() - 1})
    EXPECT_EQ(Fields(rows[i]).size(), 21u) << i;
  // At t = 5.000 the setpoint steps to (0, -20, 20) deg (Table 4, row 1).
  const auto step = Fields(rows[5000]);
  EXPECT_EQ(step[0], "5.000000");
  EXPECT_NEAR(std::stod(step[17]), -20.0, 1e-6);
  EXPECT_NEAR(std::stod(step[18]), 20.0, 1e-6);

  const Json j = ReadJson("run.json");
  ASSERT_TRUE(j.contains("config") && j.contains("metrics") && j.contains("engine"));
  EXPECT_DOUBLE_EQ(j["config"]["physics"]["dt"].get<double>(), 0.001);
  EXPECT_EQ(j["config"]["controller"], "pid");
  EXPECT_EQ(j["config"]["scenario"]["name"], "paper-table4");
  EXPECT_EQ(j["config"]["controllers"]["pid"]["kp"], Json::parse("[60.0, 60.0, 45.0]"));
  EXPECT_EQ(j["config"]["tank"]["size"], Json::parse("[30.0, 10.0, 10.0]"));
  EXPECT_EQ(j["config"]["scenario"]["schedule"].size(), 10u);
  ASSERT_TRUE(j["metrics"]["segments"].is_array());
  EXPECT_EQ(j["metrics"]["segments"].size(), 10u);
  EXPECT_EQ(j["engine"]["steps"].get<long>(), kPaperSteps);
  EXPECT_GT(j["engine"]["wall_s"].get<double>(), 0.0);
  EXPECT_LT(j["engine"]["wall_s"].get<double>(), 5.0);
  EXPECT_FALSE(j["engine"]["diverged"].get<bool>());
  // The open-water tank is never touched (issue: "so the run touches no wall").
  EXPECT_EQ(j["engine"]["contact_steps"].get<long>(), 0);

  // stdout has the per-segment table too.
  EXPECT_NE(o.out.find("| seg |"), std::string::npos);
  EXPECT_NE(o.out.find("50000 steps"), std::string::npos) << o.out;
}

TEST_F(CliTest, EveryTenKeepsEveryTenthRow) {
  const Outcome o = Run({"run", "--scenario", "paper-table4", "--controller", "adaptive",
                         "--every", "10", "--csv", Path("run.csv")});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::vector<std::string> rows = CsvRows(ReadFile(Path("run.csv")));
  ASSERT_EQ(rows.size(), 5000u);
  EXPECT_EQ(Fields(rows[0])[0], "0.000000");
  EXPECT_EQ(Fields(rows[1])[0], "0.010000");
  EXPECT_EQ(Fields(rows.back())[0], "49.990000");
}

TEST_F(CliTest, SameCommandTwiceGivesIdenticalCsv) {
  for (const char* controller : {"pid", "adaptive"}) {
    std::string csv[2];
    for (int k = 0; k < 2; ++k) {
      const std::string file = Path(std::string(controller) + std::to_string(k) + ".csv");
      const Outcome o = Run({"run", "--scenario", "paper-table4", "--controller", controller,
                             "--every", "5", "--csv", file});
      ASSERT_EQ(o.status, 0) << controller << ": " << o.err;
      csv[k] = ReadFile(file);
    }
    EXPECT_EQ(Lines(csv[0]).size(), 1u + kPaperSteps / 5) << controller;
    EXPECT_TRUE(csv[0] == csv[1]) << controller << " runs differ";
  }
}

TEST_F(CliTest, SetReachesTheRun) {
  const Outcome o = Run({"run", "--scenario", "paper-table4", "--set", "physics.dt=0.0005",
                         "--csv", Path("run.csv"), "--json", Path("run.json")});
  ASSERT_EQ(o.status, 0) << o.err;
  const Json j = ReadJson("run.json");
  EXPECT_EQ(j["engine"]["steps"].get<long>(), 2 * kPaperSteps);
  EXPECT_DOUBLE_EQ(j["config"]["physics"]["dt"].get<double>(), 0.0005);
  EXPECT_DOUBLE_EQ(j["config"]["controllers"]["rate_hz"].get<double>(), 1000.0);
  // One row per control step: the controller still runs at 1 kHz.
  const std::vector<std::string> rows = CsvRows(ReadFile(Path("run.csv")));
  ASSERT_EQ(rows.size(), static_cast<size_t>(kPaperSteps));
  EXPECT_EQ(Fields(rows[1])[0], "0.001000");
}

TEST_F(CliTest, ControllerFlagWinsOverSet) {
  const Outcome o = Run({"run", "--set", "controller=pid", "--controller", "adaptive", "--set",
                         "controllers.pid.kp=[1,2,3]", "--json", Path("run.json"), "--every",
                         "100"});
  ASSERT_EQ(o.status, 0) << o.err;
  const Json j = ReadJson("run.json");
  EXPECT_EQ(j["config"]["controller"], "adaptive");
  EXPECT_EQ(j["config"]["controllers"]["pid"]["kp"], Json::parse("[1.0, 2.0, 3.0]"));
}

TEST_F(CliTest, DivergedRunStopsWritesWhatItHasAndExitsThree) {
  // The first step (t = 5 s, 28 deg) turns the vehicle faster than 0.5 rad/s.
  const Outcome o = Run({"run", "--scenario", "paper-table4", "--set", "physics.max_rate=0.5",
                         "--csv", Path("run.csv"), "--json", Path("run.json")});
  EXPECT_EQ(o.status, 3) << o.err;
  EXPECT_NE(o.err.find("diverged"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("physics.max_rate"), std::string::npos) << o.err;
  const std::vector<std::string> rows = CsvRows(ReadFile(Path("run.csv")));
  EXPECT_GT(rows.size(), 5000u);  // the first 5 s hold level and are within the bound
  EXPECT_LT(rows.size(), static_cast<size_t>(kPaperSteps));
  const Json j = ReadJson("run.json");
  EXPECT_TRUE(j["engine"]["diverged"].get<bool>());
  EXPECT_EQ(j["engine"]["samples"].get<size_t>(), rows.size());
  EXPECT_LT(j["engine"]["steps"].get<long>(), kPaperSteps);
  // The last row written is before the fault, and finite.
  const auto last = Fields(rows.back());
  ASSERT_EQ(last.size(), 21u);
  for (const auto& cell : last) EXPECT_EQ(cell.find("nan"), std::string::npos) << rows.back();
}

TEST_F(CliTest, InertiaEstimateFarAboveTrueInertiaDiverges) {
  // The PID scales its torque by I-hat (MODEL.md (36)); with I-hat 250x the true inertia the
  // discrete loop at 1 ms is unstable and the first step at t = 5 s blows the rate bound up.
  // I-hat is set, or it would follow the vehicle.
  const Outcome o = Run({"run", "--scenario", "paper-table4", "--controller", "pid", "--set",
                         "vehicle.inertia=[0.001,0.001,0.001]", "--set",
                         "controllers.pid.inertia_estimate=[0.2568,0.3841,0.3716]", "--csv",
                         Path("run.csv")});
  EXPECT_EQ(o.status, 3) << o.err;
  EXPECT_NE(o.err.find("diverged"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("physics.max_rate = 100"), std::string::npos) << o.err;
  EXPECT_EQ(Lines(o.err).size(), 1u) << o.err;
  const std::vector<std::string> rows = CsvRows(ReadFile(Path("run.csv")));
  EXPECT_GT(rows.size(), 5000u);
  EXPECT_LT(rows.size(), 6000u);
}

TEST_F(CliTest, CompareRunsBothControllersAndGivesVerdict) {
  const Outcome o = Run({"compare", "--scenario", "paper-table4", "--json", Path("cmp.json")});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::vector<std::string> lines = Lines(o.out);
  size_t header = lines.size();
  for (size_t i = 0; i < lines.size(); ++i)
    if (lines[i].rfind("| seg", 0) == 0) header = i;
  ASSERT_LT(header + 1, lines.size()) << o.out;
  for (const char* col : {"2% PID", "5% adaptive", "overshoot % PID", "IAE PID", "energy PID",
                          "peak Nm adaptive", "sat % PID"})
    EXPECT_NE(lines[header].find(col), std::string::npos) << col;
  EXPECT_EQ(lines[header + 1].rfind("|---", 0), 0u);
  int rows = 0;
  for (size_t i = header + 2; i < lines.size() && lines[i].rfind("| ", 0) == 0; ++i) {
    EXPECT_EQ(lines[i].rfind("| " + std::to_string(rows) + " |", 0), 0u) << lines[i];
    ++rows;
  }
  EXPECT_EQ(rows, 10);
  int verdicts = 0;
  std::string verdict_line;
  for (const auto& l : lines)
    if (l.rfind("Verdict:", 0) == 0) ++verdicts, verdict_line = l;
  EXPECT_EQ(verdicts, 1) << o.out;

  const Json j = ReadJson("cmp.json");
  for (const char* c : {"pid", "adaptive"}) {
    ASSERT_TRUE(j.contains(c)) << c;
    EXPECT_EQ(j[c]["metrics"]["segments"].size(), 10u) << c;
    EXPECT_EQ(j[c]["engine"]["steps"].get<long>(), kPaperSteps) << c;
    EXPECT_GT(j[c]["engine"]["wall_s"].get<double>(), 0.0) << c;
  }
  ASSERT_TRUE(j.contains("verdict"));
  EXPECT_EQ(verdict_line, "Verdict: " + j["verdict"].get<std::string>() + ".");
  // Both controllers really ran: their step responses differ.
  EXPECT_NE(j["pid"]["metrics"]["run"]["geodesic_iae_deg_s"].get<double>(),
            j["adaptive"]["metrics"]["run"]["geodesic_iae_deg_s"].get<double>());
}

TEST_F(CliTest, TankBumpCsvShowsContact) {
  const Outcome o = Run({"run", "--scenario", "tank-bump", "--controller", "pid", "--csv",
                         Path("run.csv"), "--json", Path("run.json")});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::vector<std::string> rows = CsvRows(ReadFile(Path("run.csv")));
  ASSERT_EQ(rows.size(), static_cast<size_t>(kPaperSteps));
  size_t contact_rows = 0;
  for (const auto& r : rows) {
    const auto f = Fields(r);
    ASSERT_EQ(f.size(), 21u);
    EXPECT_TRUE(f[20] == "0" || f[20] == "1") << r;
    contact_rows += f[20] == "1";
  }
  EXPECT_GE(contact_rows, 1u);
  const Json j = ReadJson("run.json");
  EXPECT_EQ(j["config"]["tank"]["size"], Json::parse("[4.0, 3.0, 2.5]"));
  EXPECT_GT(j["engine"]["contact_steps"].get<long>(), 0);
  EXPECT_LT(j["engine"]["max_penetration_m"].get<double>(), 0.005);
}

// The MCAP recording (issue 15; its reading by Foxglove's readers is tests/mcap/check_mcap.mjs):
// a diverged run's file is complete and ends with the fault; contacts are events; a refused
// run leaves no file and no temporary.
TEST_F(CliTest, McapRecordsTheFaultAndContacts) {
  const Outcome o = Run({"run", "--scenario", "paper-table4", "--set", "physics.max_rate=0.5",
                         "--mcap", Path("diverged.mcap"), "--mcap-compression", "none"});
  EXPECT_EQ(o.status, 3) << o.err;
  const std::string d = ReadFile(Path("diverged.mcap"));
  ASSERT_GT(d.size(), 16u);
  EXPECT_EQ(d.substr(0, 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(d.substr(d.size() - 8), std::string("\x89MCAP0\r\n", 8)) << "a whole file";
  EXPECT_NE(d.find("\"level\":4,\"message\":\"run stopped: "), std::string::npos);
  EXPECT_NE(d.find("physics.max_rate"), std::string::npos);

  const Outcome b = Run({"run", "--scenario", "tank-bump", "--controller", "pid", "--mcap",
                         Path("bump.mcap"), "--mcap-compression", "none"});
  ASSERT_EQ(b.status, 0) << b.err;
  const std::string t = ReadFile(Path("bump.mcap"));
  EXPECT_NE(t.find("contact with a tank wall began"), std::string::npos);
  EXPECT_NE(t.find("\"contact\":true"), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();

  const Outcome bad = Run({"run", "--set", "physics.dt=-1", "--mcap", Path("refused.mcap")});
  EXPECT_EQ(bad.status, 2) << bad.err;
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find("refused"), std::string::npos) << e.path();
}

// ---------------------------------------------------------------------------------------------
// Regressions: bad input that once escaped as exit 1, a crash or a silent 0-step run.

TEST_F(CliTest, HugeIndexIsBadInput) {
  const Outcome o = Run({"run", "--set", "scenario.schedule.99999999999999999999.t=1"});
  EXPECT_EQ(o.status, 2) << o.err;
}

TEST_F(CliTest, OverflowingNumberIsBadInput) {
  const Outcome o = Run({"run", "--set", "physics.dt=1e400"});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("physics.dt"), std::string::npos) << o.err;
}

TEST_F(CliTest, TinyControlRateIsBadInputNotACrash) {
  const Outcome o = Run({"run", "--set", "controllers.rate_hz=1e-300"});
  EXPECT_EQ(o.status, 2) << "raw " << o.raw << ": " << o.err;
}

TEST_F(CliTest, TinyDtIsBadInput) {
  const Outcome o = Run({"run", "--set", "physics.dt=1e-300", "--json", Path("run.json")});
  EXPECT_EQ(o.status, 2) << o.err;
}

TEST_F(CliTest, ScenarioThatIsADirectoryIsBadInput) {
  const Outcome o = Run({"run", "--scenario", dir_.string()});
  EXPECT_EQ(o.status, 2) << o.err;
}

TEST_F(CliTest, UnwritableJsonIsBadInputBeforeTheRun) {
  const Outcome o = Run({"run", "--json", "/nonexistent-auvtune-dir/x.json"});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_TRUE(o.out.empty());
}

// Issue 11: a refused run leaves no empty --json file behind (it was created before the run).
TEST_F(CliTest, RefusedRunCreatesNoJsonFile) {
  const Outcome o = Run({"run", "--set", "physics.dt=1e-300", "--json", Path("refused.json")});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_FALSE(fs::exists(Path("refused.json")));
  const Outcome bad = Run({"run", "--controller", "lqr", "--json", Path("refused2.json")});
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_FALSE(fs::exists(Path("refused2.json")));
  // The case that did leave one: the config loads, then the CSV cannot be opened.
  const Outcome csv = Run({"run", "--json", Path("refused3.json"), "--csv", "/nonexistent-auvtune-dir/x.csv"});
  EXPECT_EQ(csv.status, 2) << csv.err;
  EXPECT_FALSE(fs::exists(Path("refused3.json")));
}

// One parser for every command: --help on each (stdout, exit 0), and whole numbers refused
// when they are not whole.
TEST_F(CliTest, HelpForEveryCommand) {
  for (const std::vector<std::string>& cmd :
       std::vector<std::vector<std::string>>{{"run"}, {"compare"}, {"snapshot"}, {"report"}, {"serve"},
                                             {"sweep"}, {"sweep", "run"}, {"sweep", "plan"},
                                             {"sweep", "run-shard"}, {"sweep", "merge"}, {"sweep", "slurm"}}) {
    std::vector<std::string> args = cmd;
    args.push_back("--help");
    const Outcome o = Run(args);
    EXPECT_EQ(o.status, 0) << cmd.back() << ": " << o.err;
    EXPECT_NE(o.out.find("Usage:"), std::string::npos) << cmd.back() << ": " << o.out;
    EXPECT_NE(o.out.find(cmd.back()), std::string::npos) << o.out;
  }
  const Outcome all = Run({"--help"});
  EXPECT_EQ(all.status, 0);
  for (const char* c : {"run", "compare", "sweep", "snapshot", "report", "serve"})
    EXPECT_NE(all.out.find(c), std::string::npos) << c;
  const Outcome run = Run({"run", "--help"});
  for (const char* f : {"--scenario", "--set", "--controller", "--csv", "--json", "--every", "--config-dir"})
    EXPECT_NE(run.out.find(f), std::string::npos) << f;
}

TEST_F(CliTest, WholeNumberFlagsRefuseFractions) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"serve", "--port", "80.5"}, {"serve", "--workers", "1.5"},
                                             {"serve", "--port", "70000"}, {"serve", "--max-steps", "1e3"},
                                             {"run", "--every", "2.5"}}) {
    const Outcome o = Run(args);
    EXPECT_EQ(o.status, 2) << args[1] << ": " << o.err;
    EXPECT_EQ(o.err.rfind("usage error: " + args[1] + " " + args[2], 0), 0u) << o.err;
    EXPECT_NE(o.err.find("a whole number in ["), std::string::npos) << o.err;
  }
}

}  // namespace
