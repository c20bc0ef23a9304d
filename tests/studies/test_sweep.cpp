// Sweeps (issue 6): spec validation, seed derivation, and the determinism claim end to end with
// the real binary: a spec run whole, in three shards in another order, and resumed after a
// kill -9 gives the same runs; the merge equals the whole run byte for byte apart from timings.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "studies/sweep/random.hpp"
#include "studies/sweep/results.hpp"
#include "studies/sweep/spec.hpp"
#include "studies/sweep/sweep_dir.hpp"

namespace {

namespace fs = std::filesystem;
namespace sw = auvtune::studies::sweep;
using auvtune::engine::ConfigError;
using Json = sw::Json;

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteFile(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The results file with every "timing" object cut out: what must be equal byte for byte.
std::string WithoutTimings(const std::string& text) {
  static const std::regex timing(",\"timing\":\\{[^}]*\\}");
  return std::regex_replace(text, timing, "");
}

sw::SpecContext Context() {
  sw::SpecContext c;
  c.config_dir = std::string(AUVTUNE_SOURCE_DIR) + "/config";
  return c;
}

sw::SweepSpec Parse(const std::string& text, bool force = false) {
  sw::SpecContext c = Context();
  c.force = force;
  return sw::parse_spec(Json::parse(text), c);
}

// The field a bad spec is rejected with (empty if it is accepted).
std::string RejectedField(const std::string& text, std::string* message = nullptr) {
  try {
    Parse(text);
  } catch (const ConfigError& e) {
    if (message) *message = e.what();
    return e.field();
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Spec validation

TEST(SweepSpec, RejectsEachKindOfBadInputNamingTheField) {
  struct Case {
    const char* spec;
    const char* field;
    const char* says;
  };
  const Case cases[] = {
      {R"({"parameters": [{"path": "controllers.pid.kpp", "values": [1]}]})", "parameters[0].path",
       "did you mean controllers.pid.kp?"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "range": {"from": 1, "to": 2, "count": 0}}]})",
       "parameters[0].range.count", "is empty"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "range": {"from": 1, "to": 2, "count": -3}}]})",
       "parameters[0].range.count", "is negative"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "range": {"from": 5, "to": 5, "count": 4}}]})",
       "parameters[0].range", "empty range"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "values": []}]})", "parameters[0].values",
       "is empty"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "distribution": {"kind": "uniform", "min": 3, "max": 1}}],
           "samples": 2, "seed": 1})",
       "parameters[0].distribution", "empty range"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "values": [-1]}]})",
       "parameters[0].values[0]", "controllers.pid.kp[0] = -1 is out of range"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "range": {"from": 1, "to": 9, "count": 1001}},
                          {"path": "controllers.pid.kd", "range": {"from": 1, "to": 9, "count": 1000}}]})",
       "parameters", "1001000 runs"},
      {R"({"samples": -2})", "samples", "is negative"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "distribution": {"kind": "relative", "percent": 10}}],
           "samples": 3})",
       "seed", "is missing"},
      {R"({"parameters": [{"path": "controller", "distribution": {"kind": "relative", "percent": 10}}],
           "samples": 3, "seed": 1})",
       "parameters[0].distribution", "numeric target"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "distribution": {"kind": "poisson"}}], "samples": 3, "seed": 1})",
       "parameters[0].distribution.kind", "not a distribution"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "values": [1]}, {"path": "controllers.pid.kp[2]", "values": [1]}]})",
       "parameters[1]", "parameters[0] sets too"},
      {R"({"parameterz": []})", "parameterz", "did you mean parameters?"},
      {R"({"parameters": [{"path": "controllers.pid.kp", "rnage": {}}]})", "parameters[0].rnage",
       "did you mean parameters[0].range?"},
      {R"({"scenario": "no-such-scenario"})", "scenario", "not found"},
      {R"({"set": {"physics.dt": 0}})", "set.physics.dt", "out of range"},
      {R"({"metrics": ["run.geodesic_iae"]})", "metrics[0]", "is not a metric"},
      {R"({"metrics": ["engine.wall_s"]})", "metrics[0]", "is a timing"},
      {R"({"metrics": ["segments[10].settling_2pct_s"]})", "metrics[0]", "K < 10"},
      {R"({"metrics": ["run.peak_torque_Nm"], "rank_by": "run.geodesic_iae_deg_s"})", "rank_by",
       "not one of the kept metrics"},
      {R"({"samples": 5})", "samples", "repeats identical runs"},
      {R"({"mcap": {"compression": "lz4"}})", "mcap.compression", "zstd, none"},
      {R"({"mcap": {"every": 0}})", "mcap.every", "is empty"},
      {R"({"mcap": {"evry": 10}})", "mcap.evry", "did you mean mcap.every?"},
      {R"({"mcap": "yes"})", "mcap", "true, false"},
      {R"({"parameters": [{"path": "controllers.adaptive.theta0", "distribution": {"kind": "relative", "percent": 20}}],
           "samples": 3, "seed": 1})",
       "parameters[0].distribution", "a share of 0 is always 0"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec);
    std::string message;
    EXPECT_EQ(RejectedField(c.spec, &message), c.field) << message;
    EXPECT_NE(message.find(c.says), std::string::npos) << message;
    EXPECT_NE(message.find(c.field), std::string::npos)
        << "the message names the field: " << message;
  }
}

TEST(SweepSpec, ForceLiftsTheMillionRunLimit) {
  const std::string big = R"({"parameters": [
      {"path": "controllers.pid.kp", "range": {"from": 1, "to": 9, "count": 1001}},
      {"path": "controllers.pid.kd", "range": {"from": 1, "to": 9, "count": 1000}}]})";
  EXPECT_THROW(Parse(big), ConfigError);
  EXPECT_EQ(Parse(big, true).runs, 1001000u);
}

TEST(SweepSpec, GridExpandsInNestedLoopOrderAndBroadcastsScalars) {
  const sw::SweepSpec s = Parse(R"({"parameters": [
      {"path": "controllers.pid.kp", "values": [10, 20]},
      {"path": "controllers.pid.kd", "range": {"from": 1, "to": 100, "count": 3, "scale": "log"}},
      {"path": "controller", "values": ["pid", "adaptive"]}]})");
  ASSERT_EQ(s.runs, 12u);
  const sw::RunPoint p = sw::expand(s, 7);  // kp index 1, kd index 0, controller index 1
  EXPECT_EQ(p.parameters["controllers.pid.kp"], 20);
  EXPECT_EQ(p.parameters["controllers.pid.kd"], 1.0);
  EXPECT_EQ(p.parameters["controller"], "adaptive");
  EXPECT_EQ(p.doc["controllers"]["pid"]["kp"], Json::parse("[20, 20, 20]"));
  EXPECT_EQ(sw::expand(s, 2).parameters["controllers.pid.kd"], 10.0);   // log midpoint, exactly
  EXPECT_EQ(sw::expand(s, 5).parameters["controllers.pid.kd"], 100.0);  // the end point exactly
  EXPECT_THROW(sw::expand(s, 12), std::out_of_range);
}

// ---------------------------------------------------------------------------------------------
// Seeds and draws

TEST(SweepRandom, SplitMix64MatchesTheReferenceOutputs) {
  // Vigna's splitmix64.c: seeded with 0, and with 1234567.
  sw::SplitMix64 g0(0);
  EXPECT_EQ(g0.next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(g0.next(), 0x6E789E6AA1B965F4ull);
  EXPECT_EQ(g0.next(), 0x06C45D188009454Full);
  sw::SplitMix64 g1(1234567);
  for (uint64_t want : {6457827717110365317ull, 3203168211198807973ull, 9817491932198370423ull,
                        4593380528125082431ull, 16408922859458223821ull})
    EXPECT_EQ(g1.next(), want);
}

TEST(SweepRandom, RandomAccessEqualsTheStream) {
  sw::SplitMix64 g(42);
  for (uint64_t k = 0; k < 1000; ++k) EXPECT_EQ(sw::splitmix64_at(42, k), g.next()) << k;
}

TEST(SweepRandom, UniformAndNormalHaveTheirMoments) {
  sw::SplitMix64 g(7);
  double su = 0, sn = 0, sn2 = 0, lo = 1, hi = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = g.uniform01();
    lo = std::min(lo, u), hi = std::max(hi, u), su += u;
    const double z = g.normal();
    sn += z, sn2 += z * z;
  }
  EXPECT_GE(lo, 0.0);
  EXPECT_LT(hi, 1.0);
  EXPECT_NEAR(su / n, 0.5, 0.003);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.01);
}

const char* kDrawSpec = R"({
  "parameters": [
    {"path": "controller", "values": ["pid", "adaptive"]},
    {"path": "controllers.pid.inertia_estimate", "distribution": {"kind": "relative", "percent": 50}},
    {"path": "vehicle.mass", "distribution": {"kind": "normal", "mean": 16, "sd": 1, "min": 15, "max": 17}},
    {"path": "physics.max_rate", "distribution": {"kind": "uniform", "min": 50, "max": 60}}],
  "samples": 50, "seed": 99})";

TEST(SweepRandom, EachRunDrawsTheSameInAnyOrder) {
  const sw::SweepSpec s = Parse(kDrawSpec);
  std::vector<Json> forward, backward(s.runs);
  for (uint64_t i = 0; i < s.runs; ++i) forward.push_back(sw::expand(s, i).parameters);
  for (uint64_t i = s.runs; i-- > 0;) backward[i] = sw::expand(s, i).parameters;
  EXPECT_EQ(forward, backward);
  for (uint64_t i = 0; i < s.runs; ++i) {
    EXPECT_EQ(sw::run_seed(s, i), sw::splitmix64_at(99, i));
    const Json& p = forward[i];
    for (const Json& f : p["controllers.pid.inertia_estimate"])
      EXPECT_TRUE(f >= 0.5 && f <= 1.5) << f;
    EXPECT_TRUE(p["vehicle.mass"] >= 15.0 && p["vehicle.mass"] <= 17.0) << p;
    EXPECT_TRUE(p["physics.max_rate"] >= 50.0 && p["physics.max_rate"] < 60.0) << p;
  }
  // Unpaired: the two controllers see different draws at the same sample.
  EXPECT_NE(forward[0]["vehicle.mass"], forward[50]["vehicle.mass"]);
  // A relative draw scales the base value at its path.
  const sw::RunPoint p = sw::expand(s, 3);
  EXPECT_DOUBLE_EQ(p.doc["controllers"]["pid"]["inertia_estimate"][1].get<double>(),
                   0.3841 * p.parameters["controllers.pid.inertia_estimate"][1].get<double>());
}

TEST(SweepRandom, PairedRunsShareTheirDrawsAcrossGridPoints) {
  Json j = Json::parse(kDrawSpec);
  j["paired"] = true;
  sw::SpecContext c = Context();
  const sw::SweepSpec s = sw::parse_spec(j, c);
  for (uint64_t k = 0; k < s.samples; ++k) {
    Json pid = sw::expand(s, k).parameters, ad = sw::expand(s, s.samples + k).parameters;
    pid.erase("controller"), ad.erase("controller");
    EXPECT_EQ(pid, ad) << k;
  }
}

// Frozen draws: a change to the generator, the transforms or the index layout shows here (and
// would silently change every published Monte-Carlo).
TEST(SweepRandom, DrawsAreFrozen) {
  const sw::SweepSpec s = Parse(kDrawSpec);
  const Json p = sw::expand(s, 17).parameters;
  EXPECT_EQ(p.dump(),
            R"({"controller":"pid","controllers.pid.inertia_estimate":[0.5448713286199285,)"
            R"(0.5625126582614989,1.4600713072146063],"vehicle.mass":15.16735285146235,)"
            R"("physics.max_rate":55.201575216060135})");
}

// ---------------------------------------------------------------------------------------------
// Summaries

TEST(SweepSummary, PercentileInterpolatesBetweenOrderStatistics) {
  const std::vector<double> v = {1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(sw::percentile(v, 0.0), 1);
  EXPECT_DOUBLE_EQ(sw::percentile(v, 0.5), 3);
  EXPECT_DOUBLE_EQ(sw::percentile(v, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(sw::percentile(v, 1.0), 5);
  EXPECT_DOUBLE_EQ(sw::percentile({7}, 0.95), 7);
}

// The server's JSON summary and the printed table rank the same runs the same way.
TEST(SweepSummary, JsonSummaryAgreesWithTheTable) {
  const sw::SweepSpec spec = Parse(R"({
    "scenario": "paper-table4",
    "set": {"scenario.duration": 46},
    "parameters": [{"path": "controllers.pid.kp", "values": [40, 160]},
                   {"path": "vehicle.inertia", "distribution": {"kind": "relative", "percent": 20}}],
    "samples": 3, "seed": 5, "top": 4,
    "metrics": ["run.geodesic_iae_deg_s", "run.peak_torque_Nm"],
    "rank_by": [{"metric": "run.geodesic_iae_deg_s"}]})");
  std::map<uint64_t, sw::RunRecord> records;
  for (uint64_t i = 0; i < spec.runs; ++i) records.emplace(i, sw::run_one(spec, i, {}));
  const Json j = sw::summary_json(spec, records);
  EXPECT_EQ(j["runs"], 6);
  EXPECT_EQ(j["ok"], 6);
  ASSERT_EQ(j["best"].size(), 4u);
  double last = -1.0;
  for (const auto& b : j["best"]) {
    const double iae = b["metrics"]["run.geodesic_iae_deg_s"].get<double>();
    EXPECT_GE(iae, last) << "not ranked ascending";
    last = iae;
    EXPECT_FALSE(b.contains("timing"));
  }
  const auto best = sw::best_runs(spec, records);
  EXPECT_EQ(j["best"][0]["index"], best[0]->index);
  const std::string table = sw::summary_table(spec, records);
  EXPECT_NE(table.find("| 1 | " + std::to_string(best[0]->index) + " |"), std::string::npos)
      << table;
  ASSERT_EQ(j["spread"].size(), 2u) << "one group per grid point";
  const Json& peak = j["spread"][1]["metrics"]["run.peak_torque_Nm"];
  EXPECT_EQ(peak["n"], 3);
  std::vector<double> v;
  for (uint64_t i = 3; i < 6; ++i) v.push_back(*records.at(i).metrics[1]);
  std::sort(v.begin(), v.end());
  EXPECT_DOUBLE_EQ(peak["min"].get<double>(), v[0]);
  EXPECT_DOUBLE_EQ(peak["median"].get<double>(), v[1]);
  EXPECT_DOUBLE_EQ(peak["max"].get<double>(), v[2]);
}

// A cancelled run stops handing out runs, keeps what finished, and is not marked complete, so
// a later run resumes it (the server's shutdown).
TEST(SweepExecutor, CancelStopsEarlyAndLeavesTheFileResumable) {
  const sw::SweepSpec spec = Parse(R"({
    "scenario": "paper-table4",
    "parameters": [{"path": "controllers.pid.kp", "range": {"from": 30, "to": 90, "count": 40}}],
    "metrics": ["run.geodesic_iae_deg_s"]})");
  std::string tmpl = ::testing::TempDir() + "auvtune_cancel_XXXXXX";
  ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
  const fs::path dir = tmpl, results = dir / "results.jsonl";
  std::vector<uint64_t> all(spec.runs);
  for (uint64_t i = 0; i < spec.runs; ++i) all[i] = i;
  std::atomic<bool> cancel{false};
  sw::ExecuteOptions opt;
  opt.jobs = 2;
  opt.cancel = &cancel;
  opt.progress_interval_s = 0.001;
  opt.on_progress = [&](const sw::Progress& p) {
    if (p.done >= 3) cancel = true;
  };
  const sw::RunReport r = sw::run_into(spec, results, all, dir / "ts", opt);
  EXPECT_TRUE(r.cancelled);
  EXPECT_GE(r.records.size(), 3u);
  EXPECT_LT(r.records.size(), spec.runs) << "cancel came after the end";
  const std::string text = ReadFile(results);
  EXPECT_EQ(text.find("\"complete\""), std::string::npos) << "a cancelled file looks finished";
  sw::ExecuteOptions again;
  again.jobs = 2;
  const sw::RunReport r2 = sw::run_into(spec, results, all, dir / "ts", again);
  EXPECT_FALSE(r2.cancelled);
  EXPECT_EQ(r2.already_done, r.records.size());
  EXPECT_EQ(r2.records.size(), spec.runs);
  EXPECT_NE(ReadFile(results).find("\"complete\""), std::string::npos);
  fs::remove_all(dir);
}

// A cancel also stops the runs under way, at their next control sample: the server's shutdown
// must not wait for a long run (20,000 s of simulated time here, ~25 s of wall time) to end.
// The abandoned run is not recorded, so a later run redoes it.
TEST(SweepExecutor, CancelAbandonsRunsUnderWay) {
  const sw::SweepSpec spec = Parse(R"({
    "scenario": "paper-table4", "set": {"scenario.duration": 20000},
    "metrics": ["run.geodesic_iae_deg_s"]})");
  std::string tmpl = ::testing::TempDir() + "auvtune_abandon_XXXXXX";
  ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
  const fs::path dir = tmpl, results = dir / "results.jsonl";
  std::atomic<bool> cancel{false};
  sw::ExecuteOptions opt;
  opt.jobs = 1;
  opt.cancel = &cancel;
  opt.progress_interval_s = 0.01;
  opt.on_progress = [&](const sw::Progress& p) {
    if (p.elapsed_s > 0.2) cancel = true;
  };
  const auto t0 = std::chrono::steady_clock::now();
  const sw::RunReport r = sw::run_into(spec, results, {0}, dir / "ts", opt);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.cancelled);
  EXPECT_LT(wall_s, 3.0) << "the cancel waited for the run to end";
  EXPECT_EQ(r.records.size(), 0u);
  EXPECT_EQ(r.failed, 0u) << "an abandoned run is not a failed one";
  EXPECT_EQ(ReadFile(results), "");
  fs::remove_all(dir);
}

// A run abandoned by the cancel leaves no run-I.csv.part behind (a rerun starts it afresh), and
// the time series of the runs that finished are whole. Run 0 is long (2000 s simulated) and runs
// 1 and 2 short, so with two threads the cancel, once both short ones are done, always finds
// run 0 under way.
TEST(SweepExecutor, CancelledRunLeavesNoPartialTimeSeries) {
  const std::string text = R"({
    "scenario": "paper-table4",
    "set": {"scenario.schedule": [{"t": 0}, {"t": 0.5, "theta_deg": 10}]},
    "parameters": [{"path": "scenario.duration", "values": [2000, 1, 1.5]}],
    "metrics": ["run.geodesic_iae_deg_s"], "timeseries": {"every": 10}})";
  const sw::SweepSpec spec = Parse(text);
  std::string tmpl = ::testing::TempDir() + "auvtune_part_XXXXXX";
  ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
  const fs::path dir = tmpl, ts = dir / "ts";
  std::atomic<bool> cancel{false};
  bool part_seen = false;  // run 0's .part existed when the cancel came
  sw::ExecuteOptions opt;
  opt.jobs = 2;
  opt.cancel = &cancel;
  opt.progress_interval_s = 0.001;
  opt.on_progress = [&](const sw::Progress& p) {
    if (p.done >= 2 && !cancel) {
      part_seen = fs::exists(ts / "run-0.csv.part");
      cancel = true;
    }
  };
  const sw::RunReport r = sw::run_into(spec, dir / "results.jsonl", {0, 1, 2}, ts, opt);
  EXPECT_TRUE(r.cancelled);
  EXPECT_TRUE(part_seen) << "run 0 was not under way at the cancel; the test proves nothing";
  EXPECT_EQ(r.records.size(), 2u);
  EXPECT_EQ(r.records.count(0), 0u) << "the long run finished before the cancel";
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(ts)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"run-1.csv", "run-2.csv"}));

  // The finished runs' CSVs are the same bytes as those of a sweep that was never cancelled.
  const fs::path ts_ref = dir / "ts-ref";
  sw::ExecuteOptions whole;
  whole.jobs = 2;
  sw::run_into(spec, dir / "results-ref.jsonl", {1, 2}, ts_ref, whole);
  for (const char* name : {"run-1.csv", "run-2.csv"}) {
    const std::string csv = ReadFile(ts / name);
    EXPECT_EQ(csv, ReadFile(ts_ref / name)) << name;
    EXPECT_EQ(Lines(csv).size(), std::string(name) == "run-1.csv" ? 101u : 151u)
        << name << ": header and one row every 10 samples";
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// The binary

struct Outcome {
  int status = -1;
  std::string out, err;
};

class SweepCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "auvtune_sweep_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Path(const std::string& name) const { return dir_ / name; }

  // fork + exec, so a test can also kill the child.
  pid_t Spawn(const std::vector<std::string>& args,
              const std::map<std::string, std::string>& env = {}) {
    const std::string out = Path("stdout.txt").string(), err = Path("stderr.txt").string();
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::freopen(out.c_str(), "w", stdout);
      ::freopen(err.c_str(), "w", stderr);
      for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(AUVTUNE_BINARY));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(AUVTUNE_BINARY, argv.data());
      ::_exit(127);
    }
    return pid;
  }
  Outcome Wait(pid_t pid) {
    int raw = 0;
    ::waitpid(pid, &raw, 0);
    Outcome o;
    o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    o.out = ReadFile(Path("stdout.txt"));
    o.err = ReadFile(Path("stderr.txt"));
    return o;
  }
  Outcome Run(const std::vector<std::string>& args,
              const std::map<std::string, std::string>& env = {}) {
    return Wait(Spawn(args, env));
  }

  fs::path dir_;
};

// The paper scenario, full length (a run takes tens of ms, long enough to be killed mid-sweep):
// a gain grid of 3 with 6 damping draws each.
const char* kStudy = R"({
  "name": "determinism",
  "scenario": "paper-table4",
  "parameters": [
    {"path": "controllers.pid.kp", "values": [60, 120, 240]},
    {"name": "damping", "paths": ["vehicle.damping_quadratic", "vehicle.damping_linear"],
     "distribution": {"kind": "relative", "percent": 50}}],
  "samples": 6, "seed": 11,
  "metrics": ["steps.settled_2pct", "steps.settling_2pct_s.max", "run.geodesic_iae_deg_s",
              "run.control_energy_N2m2s", "segments[5].axes.pitch.overshoot_pct", "engine.diverged"]
})";
constexpr int kStudyRuns = 18;

TEST_F(SweepCli, WholeShardedAndKilledRunsGiveTheSameResults) {
  const std::string spec = Path("study.json").string();
  WriteFile(spec, kStudy);

  // Whole, on two threads.
  const std::string whole = Path("whole").string();
  Outcome o = Run({"sweep", "run", spec, "--out", whole, "--jobs", "2"});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string whole_text = ReadFile(fs::path(whole) / "results.jsonl");
  const std::vector<std::string> lines = Lines(whole_text);
  ASSERT_EQ(lines.size(), kStudyRuns + 1u);
  for (int i = 0; i < kStudyRuns; ++i)
    EXPECT_EQ(Json::parse(lines[i])["index"], i) << "index order";
  EXPECT_EQ(Json::parse(lines.back())["complete"], true);
  EXPECT_EQ(Json::parse(lines.back())["runs"], kStudyRuns);
  EXPECT_NE(o.out.find("## Best"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("### Spread: controllers.pid.kp = 240"), std::string::npos) << o.out;

  // Three shards, run in the order 2, 0, 1, one of them through SLURM_ARRAY_TASK_ID.
  const std::string sharded = Path("sharded").string();
  ASSERT_EQ(Run({"sweep", "plan", spec, "--shards", "3", "--out", sharded}).status, 0);
  o = Run({"sweep", "merge", sharded});
  EXPECT_EQ(o.status, 1) << "a merge before the shards ran is incomplete";
  EXPECT_NE(o.err.find("18 of 18 runs missing"), std::string::npos) << o.err;
  ASSERT_EQ(Run({"sweep", "run-shard", sharded, "--shard", "2", "--jobs", "1"}).status, 0);
  ASSERT_EQ(
      Run({"sweep", "run-shard", sharded, "--jobs", "2"}, {{"SLURM_ARRAY_TASK_ID", "0"}}).status,
      0);
  o = Run({"sweep", "merge", sharded});
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("in shards 1 (6)"), std::string::npos) << o.err;
  ASSERT_EQ(Run({"sweep", "run-shard", sharded, "--shard", "1"}).status, 0);
  o = Run({"sweep", "merge", sharded});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string merged_text = ReadFile(fs::path(sharded) / "results.jsonl");
  EXPECT_NE(merged_text, whole_text) << "timings differ, so the files do";
  EXPECT_EQ(WithoutTimings(merged_text), WithoutTimings(whole_text))
      << "byte for byte apart from timings";
  EXPECT_EQ(ReadFile(fs::path(sharded) / "summary.csv"), ReadFile(fs::path(whole) / "summary.csv"));

  // Killed (-9) after a few runs, a torn line added as a crash mid-write would leave, resumed.
  const std::string killed = Path("killed").string();
  const fs::path killed_results = fs::path(killed) / "results.jsonl";
  const pid_t child = Spawn({"sweep", "run", spec, "--out", killed, "--jobs", "1"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  size_t seen = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    seen = Lines(ReadFile(killed_results)).size();
    if (seen >= 4) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(child, SIGKILL);
  Wait(child);
  ASSERT_GE(seen, 4u);
  const std::string before = ReadFile(killed_results);
  // Whole lines only: a kill in the middle of a write would leave a torn one (dropped too).
  const size_t finished_before = std::count(before.begin(), before.end(), '\n');
  ASSERT_LT(finished_before, static_cast<size_t>(kStudyRuns)) << "the kill came after the end";
  EXPECT_EQ(before.find("\"complete\""), std::string::npos);
  // Half of a line for run 17, which never finished.
  const std::string torn = Lines(whole_text)[17].substr(0, 120);
  WriteFile(killed_results, before + torn);
  o = Run({"sweep", "run", spec, "--out", killed, "--jobs", "2"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("1 unfinished or unreadable result lines were dropped"), std::string::npos)
      << o.err;
  EXPECT_NE(o.out.find(std::to_string(finished_before) + " already done"), std::string::npos)
      << o.out;
  EXPECT_EQ(WithoutTimings(ReadFile(killed_results)), WithoutTimings(whole_text));
  EXPECT_EQ(ReadFile(fs::path(killed) / "summary.csv"), ReadFile(fs::path(whole) / "summary.csv"));

  // A rerun of a finished sweep runs nothing and leaves the file alone.
  const std::string done_text = ReadFile(killed_results);
  o = Run({"sweep", "run", spec, "--out", killed});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("18 already done, 0 run now"), std::string::npos) << o.out;
  EXPECT_EQ(ReadFile(killed_results), done_text);
}

TEST_F(SweepCli, BadInputExitsTwoNamingTheField) {
  const std::string spec = Path("s.json").string();
  WriteFile(
      spec,
      R"({"parameters": [{"path": "controllers.pid.kd", "range": {"from": 1, "to": 2, "count": -1}}]})");
  Outcome o = Run({"sweep", "run", spec, "--out", Path("a").string()});
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err,
            "spec error: parameters[0].range.count = -1 is negative; valid: a whole number in [1, "
            "1000000]\n");
  EXPECT_FALSE(fs::exists(Path("a"))) << "nothing written for a bad spec";

  WriteFile(spec,
            R"({"parameters": [{"path": "controllers.pid.kd", "values": [10, 20, 30, 40]}]})");
  ASSERT_EQ(Run({"sweep", "plan", spec, "--shards", "4", "--out", Path("p").string()}).status, 0);
  o = Run({"sweep", "run-shard", Path("p").string(), "--shard", "4"});
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--shard 4 is out of range; valid: 0 to 3"), std::string::npos) << o.err;
  o = Run({"sweep", "run-shard", Path("p").string()}, {{"SLURM_ARRAY_TASK_ID", "9"}});
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("SLURM_ARRAY_TASK_ID 9 is out of range"), std::string::npos) << o.err;
  o = Run({"sweep", "plan", spec, "--shards", "-2", "--out", Path("q").string()});
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--shards -2 is negative"), std::string::npos) << o.err;

  // Another spec into a folder that holds results: refused, the results kept.
  WriteFile(spec, R"({"parameters": [{"path": "controllers.pid.kd", "values": [10, 20]}]})");
  o = Run({"sweep", "plan", spec, "--shards", "2", "--out", Path("p").string()});
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("holds another spec"), std::string::npos) << o.err;

  o = Run(
      {"sweep", "slurm", spec, "--shards", "2", "--out", Path("z").string(), "--time", "1 hour"});
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--time 1 hour is not a Slurm time"), std::string::npos) << o.err;
}

TEST_F(SweepCli, TimeSeriesAreWrittenWhenAsked) {
  const std::string spec = Path("ts.json").string();
  WriteFile(
      spec,
      R"({"set": {"scenario.duration": 2, "scenario.schedule": [{"t": 0}, {"t": 1, "theta_deg": 10}]},
                      "parameters": [{"path": "controller", "values": ["pid", "adaptive"]}],
                      "timeseries": {"every": 100}})");
  const Outcome o = Run({"sweep", "run", spec, "--out", Path("out").string()});
  ASSERT_EQ(o.status, 0) << o.err;
  for (int i = 0; i < 2; ++i) {
    const std::vector<std::string> rows =
        Lines(ReadFile(Path("out") / "timeseries" / ("run-" + std::to_string(i) + ".csv")));
    ASSERT_EQ(rows.size(), 21u) << "header and 2000 samples / 100";
    EXPECT_EQ(rows[0].substr(0, 8), "t,x,y,z,");
  }
  EXPECT_FALSE(fs::exists(Path("out") / "timeseries" / "run-0.csv.part"));
}

// "mcap": each run recorded as MCAP beside its CSV (issue 15), at its own rate; a stale
// temporary of a run redone after a kill is swept, one of a run not redone is not.
TEST_F(SweepCli, McapRecordingsAreWrittenWhenAsked) {
  const std::string spec = Path("mcap.json").string();
  WriteFile(
      spec,
      R"({"set": {"scenario.duration": 2, "scenario.schedule": [{"t": 0}, {"t": 1, "theta_deg": 10}]},
                      "parameters": [{"path": "controller", "values": ["pid", "adaptive"]}],
                      "timeseries": {"every": 100}, "mcap": {"every": 10, "compression": "none"}})");
  const fs::path ts = Path("out") / "timeseries";
  fs::create_directories(ts);
  WriteFile((ts / ".run-1.mcap.tmp-AbCdEf").string(), "torn");
  WriteFile((ts / ".run-7.mcap.tmp-AbCdEf").string(), "another shard's");
  const Outcome o = Run({"sweep", "run", spec, "--out", Path("out").string()});
  ASSERT_EQ(o.status, 0) << o.err;
  for (int i = 0; i < 2; ++i) {
    const std::string m = ReadFile(ts / ("run-" + std::to_string(i) + ".mcap"));
    ASSERT_GT(m.size(), 16u);
    EXPECT_EQ(m.substr(0, 8), std::string("\x89MCAP0\r\n", 8));
    EXPECT_EQ(m.substr(m.size() - 8), std::string("\x89MCAP0\r\n", 8));
    // A state message per 10th of the 2000 samples (only the state has attitude_desired).
    size_t states = 0;
    for (size_t at = 0; (at = m.find("\"attitude_desired\":{\"euler_deg\":{\"roll\":", at)) != std::string::npos; ++at) ++states;
    EXPECT_EQ(states, 200u) << "run " << i;
    EXPECT_EQ(m.find("/auv/theta_hat") != std::string::npos, i == 1) << "adaptive: run 1";
  }
  EXPECT_FALSE(fs::exists(ts / ".run-1.mcap.tmp-AbCdEf")) << "swept: run 1 was redone";
  EXPECT_TRUE(fs::exists(ts / ".run-7.mcap.tmp-AbCdEf")) << "not this sweep's run";
}

TEST_F(SweepCli, SlurmScriptRunsEveryShardAsAnArray) {
  const std::string spec = Path("s.json").string();
  WriteFile(
      spec,
      R"({"name": "gains", "parameters": [{"path": "controllers.pid.kd", "range": {"from": 5, "to": 40, "count": 16}}]})");
  const Outcome o = Run({"sweep", "slurm", spec, "--shards", "8", "--out", Path("c").string(),
                         "--partition", "debug", "--time", "0:30:00"});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string script = ReadFile(Path("c") / "sweep.sbatch");
  EXPECT_EQ(script.rfind("#!/bin/bash\n", 0), 0u);
  for (const std::string& want : std::vector<std::string>{
           "#SBATCH --array=0-7\n", "#SBATCH --partition=debug\n", "#SBATCH --time=0:30:00\n",
           "#SBATCH --job-name=auvtune-gains\n", " sweep run-shard " + Path("c").string() + " "})
    EXPECT_NE(script.find(want), std::string::npos) << want << "\n" << script;
  EXPECT_TRUE(fs::is_directory(Path("c") / "logs"));
  EXPECT_NE(o.out.find("sbatch " + Path("c").string() + "/sweep.sbatch"), std::string::npos)
      << o.out;
  EXPECT_EQ(sw::load_plan(Path("c")).shards, 8u);
}

}  // namespace
