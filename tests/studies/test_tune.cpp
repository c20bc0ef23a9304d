// The tuner (issue 13): spec validation with the field named, the cost's aggregates against
// their closed forms, and real small tunes on a 4 s scenario: the best candidate's re-run through
// the config files and its --set list reproduces its recorded metrics exactly, the evaluations do
// not depend on the number of threads, constraints are honoured, Monte-Carlo draws are common to
// every candidate, a Pareto run gives a front, and a folder holding another spec is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "io/config_json.hpp"
#include "io/json_text.hpp"
#include "simulation.hpp"
#include "studies/analysis/analysis.hpp"
#include "studies/tune/tuner.hpp"

namespace {

namespace fs = std::filesystem;
namespace tn = auvtune::studies::tune;
using auvtune::engine::ConfigError;
using Json = auvtune::io::Json;

const std::string kTestDir = std::string(AUVTUNE_SOURCE_DIR) + "/tests/studies/tune";
const std::string kConfigDir = std::string(AUVTUNE_SOURCE_DIR) + "/config";

Json SmallSpec() { return *auvtune::io::parse_json_file(kTestDir + "/small.json"); }

tn::TuneSpec Parse(const Json& j) {
  tn::TuneContext ctx;
  ctx.config_dir = kConfigDir;
  ctx.spec_dir = kTestDir;
  return tn::parse_tune_spec(j, ctx);
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class TuneDir : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "auvtune_tune_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  tn::TuneResult Tune(const tn::TuneSpec& spec, const std::string& name, int jobs) {
    tn::TuneOptions o;
    o.jobs = jobs;
    tn::prepare_dir(dir_ / name, tn::make_plan(spec));
    return tn::run_tune(spec, dir_ / name, o);
  }
  fs::path dir_;
};

// Every evaluation keyed by (task, eval), without its timing.
std::map<std::pair<uint64_t, uint64_t>, Json> Evaluations(const tn::TuneSpec& spec,
                                                          const tn::TuneResult& r) {
  std::map<std::pair<uint64_t, uint64_t>, Json> m;
  for (const auto& rec : r.records) {
    Json j = tn::to_json(spec, rec.e);
    j.erase("wall_s");
    m[{rec.task, rec.eval}] = j;
  }
  return m;
}

// ---------------------------------------------------------------------------------------------
// Spec validation: each bad field is refused with its name.

struct BadSpec {
  const char* what;
  std::string pointer;  // JSON pointer to change
  Json value;           // the bad value (null with remove: the key removed)
  bool remove;
  std::string field;    // ConfigError::field() expected
};

TEST(TuneSpec, EachBadFieldIsNamed) {
  const std::vector<BadSpec> cases = {
      {"unknown top key", "/budget", 3, false, "budget"},
      {"missing controller", "/controller", nullptr, true, "controller"},
      {"bad controller", "/controller", "lqr", false, "controller"},
      {"unknown parameter path", "/parameters/0/path", "controllers.pid.kq", false, "parameters[0].path"},
      {"another controller's gain", "/parameters/0/path", "controllers.adaptive.kd", false, "parameters[0].path"},
      {"min not below max", "/parameters/1/min", 500, false, "parameters[1]"},
      {"log with min 0", "/parameters/2/min", 0, false, "parameters[2].log"},
      {"non-finite bound", "/parameters/0/max", "inf", false, "parameters[0].max"},
      {"per_axis on a scalar", "/parameters/0", Json::parse(R"J({"path": "controllers.torque_limit", "min": 1, "max": 90, "per_axis": true})J"), false, "parameters[0].per_axis"},
      {"missing scenarios", "/scenarios", nullptr, true, "scenarios"},
      {"unknown scenario", "/scenarios/0", "no-such-scenario", false, "scenarios[0]"},
      {"zero weight", "/scenarios/0", Json{{"name", "short-steps.json"}, {"weight", 0}}, false, "scenarios[0].weight"},
      {"unknown metric", "/objective/0/metric", "run.speed", false, "objective[0].metric"},
      {"bad reduce", "/objective/0/reduce", "median", false, "objective[0].reduce"},
      {"reduce over a run metric", "/objective/0/metric", "run.peak_torque_Nm", false, "objective[0].metric"},
      {"pulses without pulses", "/objective/0/metric", "pulses.recovery_s", false, "objective[0].metric"},
      {"negative weight", "/objective/0/weight", -1, false, "objective[0].weight"},
      {"unknown algorithm", "/optimizer/global", "GN_MAGIC", false, "optimizer.global"},
      {"budget zero", "/optimizer/budget", 0, false, "optimizer.budget"},
      {"negative starts", "/optimizer/starts", -2, false, "optimizer.starts"},
      {"fractional seed", "/optimizer/seed", 1.5, false, "optimizer.seed"},
      {"unknown margin", "/constraints", Json::parse(R"J([{"metric": "analysis.phase_margin", "min": 30}])J"), false, "constraints[0].metric"},
      {"constraint with both limits", "/constraints", Json::parse(R"J([{"metric": "run.peak_torque_Nm", "max": 40, "min": 1}])J"), false, "constraints[0]"},
      {"robust without seed", "/robust", Json::parse(R"J({"parameters": [{"path": "vehicle.damping_linear", "distribution": {"kind": "relative", "percent": 30}}], "count": 4})J"), false, "robust.seed"},
      {"robust grid values", "/robust", Json::parse(R"J({"parameters": [{"path": "vehicle.damping_linear", "values": [1, 2]}], "count": 4, "seed": 1})J"), false, "robust.parameters[0].distribution"},
      {"robust bad percent", "/robust", Json::parse(R"J({"parameters": [{"path": "vehicle.damping_linear", "distribution": {"kind": "relative", "percent": 130}}], "count": 4, "seed": 1})J"), false, "robust.parameters[0].distribution.percent"},
      {"robust on a tuned path", "/robust", Json::parse(R"J({"parameters": [{"path": "controllers.pid.kp", "distribution": {"kind": "relative", "percent": 10}}], "count": 4, "seed": 1})J"), false, "robust.parameters"},
      {"pareto unknown term", "/pareto", Json::parse(R"J({"minimise": "mean(steps.settling_2pct_s)", "limit": "energy", "points": 4})J"), false, "pareto.limit"},
  };
  for (const auto& c : cases) {
    Json j = SmallSpec();
    const Json::json_pointer p(c.pointer);
    if (c.remove)
      j[p.parent_pointer()].erase(p.back());
    else
      j[p] = c.value;
    try {
      Parse(j);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), c.field) << c.what << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << c.what << ": " << e.what();
    }
  }
}

TEST(TuneSpec, DefaultsAndCoordinates) {
  const tn::TuneSpec s = Parse(SmallSpec());
  EXPECT_EQ(s.dims, 3u);  // one value for all three axes of each gain
  EXPECT_EQ(s.optimizer.global, "GN_CRS2_LM");
  EXPECT_EQ(s.optimizer.local, "LN_BOBYQA");
  Json j = SmallSpec();
  j["parameters"][0]["per_axis"] = true;
  j["constraints"] = Json::parse(R"J([{"metric": "run.peak_torque_Nm", "max": 40}])J");
  const tn::TuneSpec c = Parse(j);
  EXPECT_EQ(c.dims, 5u);
  EXPECT_EQ(c.optimizer.global, "GN_ISRES");  // the constrained defaults
  EXPECT_EQ(c.optimizer.local, "LN_COBYLA");
  // One coordinate: BOBYQA cannot, so the default local method is SBPLX; asked for, it is refused.
  Json one = SmallSpec();
  one["parameters"] = Json::parse(R"J([{"path": "controllers.pid.kp", "min": 1, "max": 2000, "log": true}])J");
  EXPECT_EQ(Parse(one).optimizer.local, "LN_SBPLX");
  one["optimizer"]["local"] = "LN_BOBYQA";
  EXPECT_THROW(Parse(one), ConfigError);
  // The unit box's corners are the bounds exactly; the middle of a log bound is the geometric mean.
  const Json lo = tn::parameter_values(s, {0, 0, 0}), hi = tn::parameter_values(s, {1, 1, 1});
  EXPECT_EQ(lo["controllers.pid.kp"], Json::parse("[1.0, 1.0, 1.0]"));
  EXPECT_EQ(hi["controllers.pid.kd"], Json::parse("[400.0, 400.0, 400.0]"));
  const Json mid = tn::parameter_values(s, {0.5, 0.5, 0.5});
  EXPECT_NEAR(mid["controllers.pid.ki"][0].get<double>(), std::sqrt(0.1 * 100), 1e-12);
  // The start is the config's gain (kp 60, the first component), clipped to the bounds.
  const Json start = tn::parameter_values(s, tn::unit_of_start(s));
  EXPECT_NEAR(start["controllers.pid.kp"][0].get<double>(), 60.0, 1e-9);
  EXPECT_NEAR(start["controllers.pid.kd"][2].get<double>(), 35.0, 1e-9);
}

TEST(TuneAggregate, ClosedForms) {
  const std::vector<double> v = {4, 1, 3, 2, 10};
  EXPECT_DOUBLE_EQ(tn::aggregate(tn::Aggregate::kMean, v), 4.0);
  EXPECT_DOUBLE_EQ(tn::aggregate(tn::Aggregate::kMedian, v), 3.0);
  EXPECT_DOUBLE_EQ(tn::aggregate(tn::Aggregate::kWorst, v), 10.0);
  EXPECT_DOUBLE_EQ(tn::aggregate(tn::Aggregate::kWorst, v, false), 1.0);
  // p95 by linear interpolation between order statistics: position 0.95 x 4 = 3.8.
  EXPECT_DOUBLE_EQ(tn::aggregate(tn::Aggregate::kP95, v), 4 + 0.8 * (10 - 4));
}

// ---------------------------------------------------------------------------------------------
// Real tunes on the 4 s scenario.

TEST_F(TuneDir, BestReRunReproducesItsRecordedMetricsExactly) {
  const tn::TuneSpec spec = Parse(SmallSpec());
  const tn::TuneResult r = Tune(spec, "a", 2);
  ASSERT_EQ(r.records.size(), 40u);
  ASSERT_TRUE(r.best.has_value());
  const tn::EvalRecord& best = r.records[*r.best];
  // The best is the lowest feasible objective of all.
  for (const auto& rec : r.records)
    if (rec.e.feasible && rec.e.objective) EXPECT_GE(*rec.e.objective, *best.e.objective);
  // It improved on the start (the config's gains leave a step unsettled: 2 s of penalty).
  ASSERT_TRUE(r.start.has_value());
  EXPECT_LT(*best.e.objective, *r.records[*r.start].e.objective);
  // best.json's --set list through the config files, as `auvtune run` loads it.
  const Json best_json = *auvtune::io::parse_json_file(dir_ / "a" / tn::kBestFile);
  EXPECT_EQ(best_json["objective"].get<double>(), *best.e.objective);
  std::vector<std::string> sets;
  for (const auto& s : best_json["set"]) sets.push_back(s.get<std::string>());
  const auto cfg = auvtune::io::load_config({kConfigDir, kTestDir + "/short-steps.json", sets});
  auvtune::engine::Simulation sim(cfg);
  const auto run = auvtune::engine::run_to_end(sim, {});
  const auto q = tn::run_quantities(spec, run, cfg);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_EQ(q, best.e.scenarios[0].draws[0].q);  // bit for bit
  EXPECT_EQ(*q[0], *best.e.objective);
  // convergence.csv: one row per evaluation, and its best-so-far ends at the best.
  const std::string csv = ReadFile(dir_ / "a" / tn::kConvergenceFile);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 41);
}

TEST_F(TuneDir, SameSeedSameEvaluationsWhateverTheThreads) {
  const tn::TuneSpec spec = Parse(SmallSpec());
  const tn::TuneResult one = Tune(spec, "one", 1);
  const tn::TuneResult two = Tune(spec, "two", 2);
  EXPECT_EQ(Evaluations(spec, one), Evaluations(spec, two));
  EXPECT_EQ(ReadFile(dir_ / "one" / tn::kBestFile), ReadFile(dir_ / "two" / tn::kBestFile));
  EXPECT_EQ(ReadFile(dir_ / "one" / tn::kConvergenceFile), ReadFile(dir_ / "two" / tn::kConvergenceFile));
  // Another seed: other evaluations (the draws of the second start and of CRS2 differ).
  Json j = SmallSpec();
  j["optimizer"]["seed"] = 4u;
  const tn::TuneSpec other = Parse(j);
  EXPECT_NE(Evaluations(other, Tune(other, "other", 2)), Evaluations(spec, one));
}

TEST_F(TuneDir, ResumeReusesEveryEvaluationAndGivesTheSameResult) {
  const tn::TuneSpec spec = Parse(SmallSpec());
  const tn::TuneResult first = Tune(spec, "r", 2);
  const std::string best = ReadFile(dir_ / "r" / tn::kBestFile);
  // A torn last line (a kill during a write): dropped, its evaluation run again.
  {
    std::ofstream out(dir_ / "r" / tn::kEvaluationsFile, std::ios::app);
    out << "{\"task\": 0, \"eval\": 3, \"x\": [0.1";
  }
  const tn::TuneResult again = Tune(spec, "r", 1);
  EXPECT_EQ(again.reused, 40u);
  EXPECT_EQ(Evaluations(spec, again), Evaluations(spec, first));
  EXPECT_EQ(ReadFile(dir_ / "r" / tn::kBestFile), best);
  // Another spec in the same folder is refused, naming --out.
  Json j = SmallSpec();
  j["optimizer"]["budget"] = 41u;
  try {
    tn::prepare_dir(dir_ / "r", tn::make_plan(Parse(j)));
    ADD_FAILURE() << "another spec was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--out");
  }
}

TEST_F(TuneDir, ConstraintsAreHonoured) {
  // Unconstrained, the best gains ride far above 20 N m; with a hard limit the best must not.
  Json j = SmallSpec();
  j["constraints"] = Json::parse(R"J([{"metric": "run.peak_torque_Nm", "max": 20}])J");
  j["optimizer"]["budget"] = 60u;
  const tn::TuneSpec spec = Parse(j);
  const tn::TuneResult r = Tune(spec, "c", 2);
  ASSERT_TRUE(r.best.has_value());
  const tn::EvalRecord& best = r.records[*r.best];
  EXPECT_TRUE(best.e.feasible);
  ASSERT_TRUE(best.e.constraints[0].has_value());
  EXPECT_LE(*best.e.constraints[0], 20.0);
  size_t infeasible = 0;
  for (const auto& rec : r.records) {
    if (!rec.e.feasible) ++infeasible;
    // Feasibility is exactly the limit on the recorded value.
    if (rec.e.constraints[0]) EXPECT_EQ(rec.e.feasible, *rec.e.constraints[0] <= 20.0);
  }
  EXPECT_GT(infeasible, 0u) << "the limit never bit: the test proves nothing";
  const Json best_json = *auvtune::io::parse_json_file(dir_ / "c" / tn::kBestFile);
  EXPECT_TRUE(best_json["feasible"].get<bool>());
}

TEST_F(TuneDir, MarginConstraintsOfTheLinearAnalysisAreHonoured) {
  // issue 14: a phase margin the fastest gains do not keep. The best keeps it, and its margin,
  // analysed again from best.json's --set list through the config files, is the recorded one.
  Json j = SmallSpec();
  j["constraints"] = Json::parse(R"J([{"metric": "analysis.phase_margin_deg", "min": 80}])J");
  j["optimizer"]["budget"] = 40u;
  const tn::TuneSpec spec = Parse(j);
  const tn::TuneResult r = Tune(spec, "m", 2);
  ASSERT_TRUE(r.best.has_value());
  const tn::EvalRecord& best = r.records[*r.best];
  EXPECT_TRUE(best.e.feasible) << best.e.why;
  size_t infeasible = 0;
  for (const auto& rec : r.records) {
    if (!rec.e.feasible) ++infeasible;
    if (rec.e.constraints[0]) EXPECT_EQ(rec.e.feasible, *rec.e.constraints[0] >= 80.0);
  }
  EXPECT_GT(infeasible, 0u) << "the margin never bit: the test proves nothing";
  const Json best_json = *auvtune::io::parse_json_file(dir_ / "m" / tn::kBestFile);
  std::vector<std::string> sets;
  for (const auto& s : best_json["set"]) sets.push_back(s.get<std::string>());
  auvtune::studies::analysis::AnalysisSpec a;
  a.config = auvtune::io::load_config({kConfigDir, kTestDir + "/short-steps.json", sets});
  a.simulate = false;
  a.bode_points = 200;
  const double pm = auvtune::studies::analysis::margin_metric(auvtune::studies::analysis::analyze(a),
                                                              "analysis.phase_margin_deg");
  EXPECT_GE(pm, 80.0);
  EXPECT_EQ(pm, *best.e.constraints[0]);
}

TEST_F(TuneDir, RobustDrawsAreCommonToEveryCandidate) {
  Json j = SmallSpec();
  j["robust"] = Json::parse(R"J({"parameters": [{"path": "vehicle.damping_linear",
      "distribution": {"kind": "relative", "percent": 30}}], "count": 3, "seed": 11,
      "aggregate": "worst"})J");
  j["optimizer"]["budget"] = 8u;
  j["optimizer"]["starts"] = 1u;
  const tn::TuneSpec spec = Parse(j);
  const tn::TuneResult r = Tune(spec, "mc", 2);
  ASSERT_EQ(r.records.size(), 8u);
  for (const auto& rec : r.records) {
    const auto& draws = rec.e.scenarios[0].draws;
    ASSERT_EQ(draws.size(), 3u);
    if (!rec.e.objective) continue;
    // worst: the cost is the largest of the draws' costs.
    double worst = 0;
    for (const auto& d : draws) worst = std::max(worst, *d.q[0]);
    EXPECT_EQ(*rec.e.objective, worst);
  }
  // The same draws (the same perturbed vehicles) for two candidates: the draw's config differs
  // from the nominal one only in the drawn path, identically for both.
  const Json values_a = tn::parameter_values(spec, r.records[0].e.x);
  const Json values_b = tn::parameter_values(spec, r.records[1].e.x);
  auto drawn = [&](const Json& values, uint64_t d) {
    auvtune::studies::sweep::SweepSpec s = spec.scenarios[0].draws;
    s.base_doc = tn::candidate_doc(spec.scenarios[0].base_doc, spec, values);
    return auvtune::studies::sweep::expand(s, d).doc["vehicle"]["damping_linear"];
  };
  for (uint64_t d = 0; d < 3; ++d) EXPECT_EQ(drawn(values_a, d), drawn(values_b, d));
  EXPECT_NE(drawn(values_a, 0), drawn(values_a, 1));
}

TEST_F(TuneDir, ParetoFrontByEpsilonConstraint) {
  Json j = SmallSpec();
  j["objective"].push_back(Json::parse(R"J({"metric": "run.control_energy_N2m2s", "weight": 0.01})J"));
  j["pareto"] = Json::parse(R"J({"minimise": "mean(steps.settling_2pct_s)",
      "limit": "run.control_energy_N2m2s", "points": 4})J");
  j["optimizer"] = Json::parse(R"J({"budget": 20, "seed": 2})J");
  const tn::TuneSpec spec = Parse(j);
  const tn::TuneResult r = Tune(spec, "p", 2);
  EXPECT_EQ(r.records.size(), 80u);  // 4 points x 20
  ASSERT_EQ(r.pareto.size(), 4u);
  // Each inner point meets its energy limit; the limits lie between the anchors' energies.
  const auto& lo_anchor = r.records[*r.pareto[1].record].e;  // energy minimised
  const auto& hi_anchor = r.records[*r.pareto[0].record].e;  // settling minimised
  const double e_lo = *lo_anchor.terms[1], e_hi = *hi_anchor.terms[1];
  EXPECT_LT(e_lo, e_hi);
  for (size_t k = 2; k < 4; ++k) {
    ASSERT_TRUE(r.pareto[k].epsilon && r.pareto[k].record);
    EXPECT_GT(*r.pareto[k].epsilon, e_lo);
    EXPECT_LT(*r.pareto[k].epsilon, e_hi);
    EXPECT_LE(*r.records[*r.pareto[k].record].e.terms[1], *r.pareto[k].epsilon);
  }
  const std::string csv = ReadFile(dir_ / "p" / tn::kParetoFile);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_NE(csv.find("point,task,epsilon,mean(steps.settling_2pct_s),run.control_energy_N2m2s"),
            std::string::npos);
}

}  // namespace
