// Reports and snapshots (issue 5, "Interfaces"): what build_report gathers, the folder and page
// it writes, where a snapshot's frame comes from, and the `snapshot` and `report` commands with
// good and bad input, run as a user would, with DISPLAY unset.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "io/config_json.hpp"
#include "io/metrics_tables.hpp"
#include "report.hpp"
#include "camera.hpp"
#include "runner.hpp"

namespace {

namespace fs = std::filesystem;
namespace r = auvtune::render;
using auvtune::engine::Config;
using auvtune::engine::ControllerKind;

Config Paper(ControllerKind k) {
  Config cfg = auvtune::io::load_config({AUVTUNE_SOURCE_DIR "/config", "paper-table4", {}});
  cfg.controller = k;
  return cfg;
}

// The frames the tests below look at, besides the report's.
r::CaptureOptions PaperFrames(const Config& cfg) {
  r::CaptureOptions o;
  o.frame_times_s = r::report_frame_times(cfg);
  o.frame_times_s->insert(o.frame_times_s->end(), {12.3456, 50.0});
  return o;
}

// The two paper runs, made once for the whole file (each is 50,000 samples).
const std::vector<r::CapturedRun>& PaperRuns() {
  static const std::vector<r::CapturedRun> runs = {
      r::capture_run(Paper(ControllerKind::kPid), PaperFrames(Paper(ControllerKind::kPid))),
      r::capture_run(Paper(ControllerKind::kAdaptive), PaperFrames(Paper(ControllerKind::kAdaptive)))};
  return runs;
}

// Every control sample of the PID paper run, as the engine gives them.
const std::vector<auvtune::engine::ControlSample>& PaperPidSamples() {
  static const std::vector<auvtune::engine::ControlSample> samples = [] {
    std::vector<auvtune::engine::ControlSample> v;
    auvtune::engine::run_config(Paper(ControllerKind::kPid),
                                [&](const auvtune::engine::ControlSample& s) { v.push_back(s); });
    return v;
  }();
  return samples;
}

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class TempDir {
 public:
  TempDir() {
    std::string t = ::testing::TempDir() + "auvtune_report_XXXXXX";
    if (!mkdtemp(t.data())) throw std::runtime_error("mkdtemp");
    path_ = t;
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct Outcome {
  int status = -1;
  std::string out, err;
};

// The binary, with DISPLAY removed from its environment: nothing may need an X server.
Outcome RunCli(const TempDir& tmp, const std::string& args) {
  const fs::path out = tmp.path() / "stdout.txt", err = tmp.path() / "stderr.txt";
  const std::string cmd = "env -u DISPLAY '" + std::string(AUVTUNE_BINARY) + "' " + args + " >'" +
                          out.string() + "' 2>'" + err.string() + "'";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, ReadFile(out), ReadFile(err)};
}

// ---------------------------------------------------------------------------------------------
// Frames of a captured run

TEST(CapturedRun, FrameAtTakesTheFirstSampleAtOrAfterTAndTheTrailUpToIt) {
  const r::CapturedRun& run = PaperRuns().front();
  const auto& samples = PaperPidSamples();
  ASSERT_EQ(run.samples, 50000);  // one before each control step of 50 s at 1 kHz
  ASSERT_EQ(samples.size(), 50000u);
  const r::SceneFrame f = r::frame_at(run, 12.3456, 100);
  const auto& s = samples[12346];  // t = 12.346 s, the first at or after 12.3456
  EXPECT_DOUBLE_EQ(f.t_s, s.t_s);
  EXPECT_TRUE(f.p_N_m.isApprox(s.x.p_N_m));
  EXPECT_TRUE(f.q_NB.coeffs().isApprox(s.x.q_NB.coeffs()));
  ASSERT_TRUE(f.q_NB_desired.has_value());
  EXPECT_TRUE(f.q_NB_desired->coeffs().isApprox(s.setpoint.attitude.q_ND.coeffs()));
  EXPECT_LE(f.trail_N_m.size(), 101u);
  EXPECT_GE(f.trail_N_m.size(), 90u);
  EXPECT_TRUE(f.trail_N_m.front().isApprox(samples.front().x.p_N_m));
  EXPECT_TRUE(f.trail_N_m.back().isApprox(s.x.p_N_m)) << "the trail ends at the vehicle";
  EXPECT_TRUE(f.contacts_N_m.empty()) << "the paper run never touches a wall";
}

TEST(CapturedRun, FrameOutsideTheRunIsRefusedNamingTheSpan) {
  const r::CapturedRun& run = PaperRuns().front();
  for (double t : {-0.1, 50.1, std::nan("")}) {
    try {
      r::frame_at(run, t);
      ADD_FAILURE() << "t = " << t << " accepted";
    } catch (const std::out_of_range& e) {
      EXPECT_NE(std::string(e.what()).find("valid: [0, 50] s"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(r::frame_at(run, 50.0));
}

TEST(CapturedRun, ContactsOfATankBumpAreKeptWithTheirPoints) {
  Config cfg = auvtune::io::load_config({AUVTUNE_SOURCE_DIR "/config", "tank-bump", {}});
  // The engine's own samples say where the first contact is, its points, and how many there are.
  std::optional<auvtune::engine::ControlSample> first;
  std::vector<Eigen::Vector3d> first_pts;
  long contacts = 0;
  auvtune::engine::Simulation sim(cfg);
  while (!sim.done()) {
    const auvtune::engine::ControlSample* s = sim.step();
    if (!s || !s->contact) continue;
    ++contacts;
    if (first) continue;
    first = *s;
    const auto& cs = sim.contact_set();
    for (int i = 0; i < cs.count; ++i)
      if (cs.points[i].depth0_m > 0.0) first_pts.push_back(cs.points[i].p0_N_m);
  }
  ASSERT_TRUE(first) << "tank-bump should hit the wall";
  r::CaptureOptions o;
  o.frame_times_s = {first->t_s, 0.0};
  const r::CapturedRun run = r::capture_run(cfg, o);
  EXPECT_EQ(run.contact_samples, contacts);
  const r::SceneFrame f = r::frame_at(run, first->t_s);
  const auto& pts = f.contacts_N_m;
  ASSERT_FALSE(pts.empty());
  EXPECT_DOUBLE_EQ(f.t_s, first->t_s);
  // Contact points lie on the vehicle's box: within its half-diagonal of the centre.
  const double half_diag = 0.5 * cfg.vehicle.size_m.norm();
  for (const auto& p : pts) EXPECT_LE((p - first->x.p_N_m).norm(), half_diag + 0.02);
  ASSERT_EQ(pts.size(), std::max<size_t>(1, first_pts.size())) << "that sample's points";
  for (size_t i = 0; i < first_pts.size(); ++i) EXPECT_TRUE(pts[i].isApprox(first_pts[i]));
  EXPECT_TRUE(r::frame_at(run, 0.0).contacts_N_m.empty()) << "no contact at the start";
}

// A run that fits (the paper's 50,000 samples) gives the figures every sample, as before the
// capture decimated anything: the same pictures.
TEST(CapturedRun, ARunThatFitsKeepsEverySampleForTheFigures) {
  const r::CapturedRun& run = PaperRuns().front();
  const r::RunTrace all =
      r::trace_from_samples("PID", PaperPidSamples(), run.cfg.controllers.torque_limit_Nm);
  EXPECT_EQ(run.trace.label, "PID");
  EXPECT_EQ(run.trace.torque_limit_Nm, all.torque_limit_Nm);
  EXPECT_EQ(run.trace.t_s, all.t_s);
  EXPECT_EQ(run.trace.euler_rad, all.euler_rad);
  EXPECT_EQ(run.trace.euler_d_rad, all.euler_d_rad);
  EXPECT_EQ(run.trace.w_B_radps, all.w_B_radps);
  EXPECT_EQ(run.trace.tau_B_Nm, all.tau_B_Nm);
  EXPECT_EQ(run.frames.size(), r::report_frame_times(run.cfg).size() + 2);
}

// scenario.duration goes to 1e5 s: whatever the length, the capture holds a bounded number of
// points. 2,000 s at 100 Hz (physics.dt 0.01 s, so it runs in a second or two) is 200,000
// samples, three times what is kept whole.
TEST(CapturedRun, ALongRunIsKeptInBoundedMemory) {
  const Config cfg = auvtune::io::load_config(
      {AUVTUNE_SOURCE_DIR "/config", "paper-table4",
       {"scenario.duration=2000", "physics.dt=0.01", "controllers.rate_hz=100", "controller=\"pid\""}});
  const r::CapturedRun run = r::capture_run(cfg);
  ASSERT_FALSE(run.fault) << *run.fault;
  ASSERT_EQ(run.samples, 200000);
  const r::TraceDecimator bound;
  EXPECT_GT(static_cast<size_t>(run.samples), bound.max_points());
  EXPECT_LE(run.trace.t_s.size(), 4 * r::TraceDecimator::kMaxBuckets);
  EXPECT_GT(run.trace.t_s.size(), r::TraceDecimator::kMaxBuckets) << "still thousands of points";
  EXPECT_NO_THROW(r::validate_trace(run.trace));
  EXPECT_EQ(run.trace.t_s.front(), run_start_s(run));
  EXPECT_EQ(run.trace.t_s.back(), run_end_s(run));
  ASSERT_EQ(run.frames.size(), cfg.scenario.schedule.size() - 1) << "the report's snapshot times";
  size_t trail = 0;
  for (const auto& f : run.frames) {
    EXPECT_LE(f.frame.trail_N_m.size(), 2001u);
    trail += f.frame.trail_N_m.size();
  }
  EXPECT_LE(trail, r::CaptureOptions::kTrailBudget);
  // The report pictures it as it does a short run.
  const r::Report rep = r::build_report({run}, [] {
    r::ReportOptions o;
    o.snapshot_width_px = 64;
    o.snapshot_height_px = 48;
    o.figure_width_px = 400;
    o.figure_height_px = 300;
    o.msaa_samples = 0;
    return o;
  }());
  EXPECT_EQ(rep.figures.size(), 3u);
  EXPECT_EQ(rep.snapshots.size(), cfg.scenario.schedule.size() - 1);
  // A time that was not captured is refused, not made up.
  try {
    r::frame_at(run, 1234.5);
    ADD_FAILURE() << "t = 1234.5 s was not captured";
  } catch (const std::out_of_range& e) {
    ADD_FAILURE() << "1234.5 s is inside the run: " << e.what();
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("not captured"), std::string::npos) << e.what();
  }
  EXPECT_THROW(r::frame_at(run, 2000.5), std::out_of_range);
}

// ---------------------------------------------------------------------------------------------
// The report

// Small pictures: the tests check what is there, not how fine it is.
r::ReportOptions Sizes(int snapshot_w, int snapshot_h, int figure_w, int figure_h) {
  r::ReportOptions o;
  o.snapshot_width_px = snapshot_w;
  o.snapshot_height_px = snapshot_h;
  o.figure_width_px = figure_w;
  o.figure_height_px = figure_h;
  return o;
}

TEST(Report, PaperReportHasTheFiguresASnapshotPerStepAndCompareTable) {
  const r::ReportOptions o = Sizes(160, 90, 600, 450);
  const r::Report rep = r::build_report(PaperRuns(), o);
  ASSERT_EQ(rep.figures.size(), 3u);
  for (const auto& f : rep.figures) {
    const r::Image img = r::decode_png(f.png);
    EXPECT_EQ(img.width, 600);
    EXPECT_EQ(img.height, 450);
  }
  // Nine setpoint changes after the first row, both controllers.
  const size_t steps = PaperRuns().front().cfg.scenario.schedule.size() - 1;
  ASSERT_EQ(rep.snapshots.size(), 2 * steps);
  std::set<std::string> names;
  for (const auto& s : rep.snapshots) {
    const r::Image img = r::decode_png(s.png);
    EXPECT_EQ(img.width, 160);
    EXPECT_EQ(img.height, 90);
    names.insert(s.file);
  }
  EXPECT_EQ(names.size(), rep.snapshots.size()) << "file names collide";
  const auto c = auvtune::io::compare_tables(PaperRuns()[0].metrics, PaperRuns()[1].metrics);
  EXPECT_NE(rep.metrics_md.find(c.table_md), std::string::npos) << "not compare's table";
  EXPECT_NE(rep.metrics_md.find(c.verdict), std::string::npos);
  EXPECT_NE(rep.engine_version.find("0.1.0"), std::string::npos) << rep.engine_version;
  EXPECT_EQ(auvtune::io::Json::parse(rep.config_json)["scenario"]["name"], "paper-table4");

  // The folder: every image the page and the markdown name exists, and nothing is missing.
  TempDir tmp;
  r::write_report_dir(rep, tmp.path() / "out");
  const std::string html = ReadFile(tmp.path() / "out" / "index.html");
  const std::string md = ReadFile(tmp.path() / "out" / "report.md");
  size_t found = 0;
  const std::regex src(R"re(src="([^"]+\.png)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it) {
    ++found;
    EXPECT_TRUE(fs::exists(tmp.path() / "out" / (*it)[1].str())) << (*it)[1];
    EXPECT_NE(md.find("(" + (*it)[1].str() + ")"), std::string::npos) << "report.md lacks " << (*it)[1];
  }
  EXPECT_EQ(found, 3 + 2 * steps);
  EXPECT_NE(html.find("<table>"), std::string::npos);
  EXPECT_TRUE(fs::exists(tmp.path() / "out" / "config.json"));

  // Inlined: no file references, the same number of images as data: URIs.
  const std::string page = r::report_html(rep, true);
  EXPECT_EQ(page.find(".png\""), std::string::npos);
  size_t uris = 0;
  for (size_t at = page.find("data:image/png;base64,"); at != std::string::npos;
       at = page.find("data:image/png;base64,", at + 1))
    ++uris;
  EXPECT_EQ(uris, 3 + 2 * steps);
}

TEST(Report, OneControllerGetsTheRunTable) {
  const r::ReportOptions o = Sizes(64, 48, 400, 300);
  const r::Report rep = r::build_report({PaperRuns()[1]}, o);
  EXPECT_NE(rep.metrics_md.find(auvtune::io::run_table_md(PaperRuns()[1].metrics)),
            std::string::npos);
  EXPECT_EQ(rep.controllers, std::vector<std::string>{"adaptive"});
  EXPECT_THROW(r::build_report({}, o), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// The commands

TEST(SnapshotCommand, WritesThePicturesAskedForWithNoDisplay) {
  TempDir tmp;
  const fs::path out = tmp.path() / "snaps";
  const Outcome o = RunCli(tmp, "snapshot --scenario paper-table4 --controller adaptive --t 0 --t 5.5 "
                             "--t 50 --camera side --size 320x180 --out '" + out.string() + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  size_t n = 0;
  std::set<std::string> bytes;
  for (const auto& e : fs::directory_iterator(out)) {
    ++n;
    const r::Image img = r::read_png(e.path());
    EXPECT_EQ(img.width, 320);
    EXPECT_EQ(img.height, 180);
    bytes.insert(ReadFile(e.path()));
  }
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(bytes.size(), 3u) << "three times, three different pictures";
  EXPECT_TRUE(fs::exists(out / "snapshot-side-t00005.500.png")) << o.out;
}

TEST(SnapshotCommand, BadInputExitsTwoNamingTheFlagAndWritesNothing) {
  TempDir tmp;
  const std::string out = (tmp.path() / "never").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--camera fisheye", "valid: iso, side, top, chase"},
      {"--size 5000x100", "[1, 4096]"},
      {"--size 0x100", "[1, 4096]"},
      {"--size 640", "WxH"},
      {"--t 51", "valid: [0, 50"},
      {"--t -1", "valid: [0, 50"},
      {"--t nan", "--t nan"},
      {"--controller lqr", "valid: pid, adaptive"},
      {"--scenario nope", "nope"},
      {"--set controllers.pid.kq=1", "controllers.pid.kq"},
      {"--zoom 2", "unknown option '--zoom'"},
  };
  for (const auto& [args, expect] : cases) {
    const Outcome o = RunCli(tmp, "snapshot --scenario paper-table4 --out '" + out + "' " + args);
    EXPECT_EQ(o.status, 2) << args << ": " << o.err;
    EXPECT_NE(o.err.find(expect), std::string::npos) << args << ": " << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << "one line: " << o.err;
  }
  const Outcome o = RunCli(tmp, "snapshot --scenario paper-table4");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--out"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(out)) << "bad input created the output folder";
  // A folder that exists but takes no files (even for root) is bad input too, found before the
  // run rather than after it.
  for (const char* cmd : {"snapshot --size 64x64", "report"}) {
    const Outcome p = RunCli(tmp, std::string(cmd) + " --scenario paper-table4 --out /proc");
    EXPECT_EQ(p.status, 2) << cmd << ": " << p.err;
    EXPECT_NE(p.err.find("--out /proc"), std::string::npos) << cmd << ": " << p.err;
  }
}

// --size and the server's "size": digits, an x, digits; strtol alone would take " 12" for 12.
TEST(SnapshotCommand, SizeIsTwoWholeNumbersAndNothingElse) {
  EXPECT_EQ(r::parse_size("--size", "640x360"), std::make_pair(640, 360));
  EXPECT_EQ(r::parse_size("--size", "0012x0034"), std::make_pair(12, 34));
  EXPECT_EQ(r::parse_size("--size", "4096x1"), std::make_pair(4096, 1));
  for (const char* bad : {" 12x12", "12x 12", "\t12x12", "12x\n12", "12x12 ", "+12x12", "12x-1",
                          "12x", "x12", "12X12", "4097x1", "0x5"})
    EXPECT_THROW(r::parse_size("--size", bad), std::invalid_argument) << "'" << bad << "'";
}

TEST(ReportCommand, WritesAReportFolderAndRefusesBadControllers) {
  TempDir tmp;
  const fs::path out = tmp.path() / "rep";
  Outcome o = RunCli(tmp, "report --scenario paper-table4 --controllers adaptive --out '" + out.string() + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("3 figures, 9 snapshots"), std::string::npos) << o.out;
  for (const char* f : {"index.html", "report.md", "config.json", "fig5-attitude.png",
                        "fig6-rates.png", "fig7-moments.png", "snapshot-adaptive-step1.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const char* bad : {"--controllers lqr", "--controllers pid,pid", "--controllers pid,", "--camera x"}) {
    o = RunCli(tmp, std::string("report --scenario paper-table4 --out '") + (tmp.path() / "no").string() + "' " + bad);
    EXPECT_EQ(o.status, 2) << bad << ": " << o.err;
    EXPECT_FALSE(fs::exists(tmp.path() / "no")) << bad;
  }
}

}  // namespace
