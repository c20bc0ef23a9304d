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
#include "report_command.hpp"

namespace {

namespace fs = std::filesystem;
namespace r = auvtune::render;
using auvtune::engine::Config;
using auvtune::engine::ControllerKind;

Config Paper(ControllerKind k) {
  Config cfg = auvtune::engine::io::load_config({AUVTUNE_SOURCE_DIR "/config", "paper-table4", {}});
  cfg.controller = k;
  return cfg;
}

// The two paper runs, made once for the whole file (each is 50,000 samples).
const std::vector<r::CapturedRun>& PaperRuns() {
  static const std::vector<r::CapturedRun> runs = {r::capture_run(Paper(ControllerKind::kPid)),
                                                   r::capture_run(Paper(ControllerKind::kAdaptive))};
  return runs;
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
  ASSERT_EQ(run.samples.size(), 50000u);  // one before each control step of 50 s at 1 kHz
  const r::SceneFrame f = r::frame_at(run, 12.3456, 100);
  const auto& s = run.samples[12346];  // t = 12.346 s, the first at or after 12.3456
  EXPECT_DOUBLE_EQ(f.t_s, s.t_s);
  EXPECT_TRUE(f.p_N_m.isApprox(s.x.p_N_m));
  EXPECT_TRUE(f.q_NB.coeffs().isApprox(s.x.q_NB.coeffs()));
  ASSERT_TRUE(f.q_NB_desired.has_value());
  EXPECT_TRUE(f.q_NB_desired->coeffs().isApprox(s.setpoint.attitude.q_ND.coeffs()));
  EXPECT_LE(f.trail_N_m.size(), 101u);
  EXPECT_GE(f.trail_N_m.size(), 90u);
  EXPECT_TRUE(f.trail_N_m.front().isApprox(run.samples.front().x.p_N_m));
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
  Config cfg = auvtune::engine::io::load_config({AUVTUNE_SOURCE_DIR "/config", "tank-bump", {}});
  const r::CapturedRun run = r::capture_run(cfg);
  ASSERT_FALSE(run.contacts_N_m.empty()) << "tank-bump should hit the wall";
  const auto& [k, pts] = *run.contacts_N_m.begin();
  ASSERT_FALSE(pts.empty());
  // Contact points lie on the vehicle's box: within its half-diagonal of the centre.
  const double half_diag = 0.5 * cfg.vehicle.size_m.norm();
  for (const auto& p : pts) EXPECT_LE((p - run.samples[k].x.p_N_m).norm(), half_diag + 0.02);
  const r::SceneFrame f = r::frame_at(run, run.samples[k].t_s);
  EXPECT_EQ(f.contacts_N_m.size(), pts.size());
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
  const auto c = auvtune::engine::io::compare_tables(PaperRuns()[0].metrics, PaperRuns()[1].metrics);
  EXPECT_NE(rep.metrics_md.find(c.table_md), std::string::npos) << "not compare's table";
  EXPECT_NE(rep.metrics_md.find(c.verdict), std::string::npos);
  EXPECT_NE(rep.engine_version.find("0.1.0"), std::string::npos) << rep.engine_version;
  EXPECT_EQ(auvtune::engine::io::Json::parse(rep.config_json)["scenario"]["name"], "paper-table4");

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
  EXPECT_NE(rep.metrics_md.find(auvtune::engine::io::run_table_md(PaperRuns()[1].metrics)),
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
