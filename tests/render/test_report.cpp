// Reports and snapshots (issue 5, "Interfaces"): what build_report gathers, the folder and page
// it writes, where a snapshot's frame comes from, and the `snapshot` and `report` commands with
// good and bad input, run as a user would, with DISPLAY unset; and what the plant beyond the
// paper adds (issue 12): the thrust figure, the pulse metrics, the measured attitude.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "camera.hpp"
#include "io/config_json.hpp"
#include "io/json_text.hpp"
#include "io/metrics_tables.hpp"
#include "plot/plot.hpp"
#include "report.hpp"
#include "runner.hpp"
#include "so3.hpp"
#include "analysis_figures.hpp"
#include "tune_section.hpp"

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

// Issue 16: the one-controller report's run labels came out as a literal "**PID**" in the page.
TEST(Report, HtmlRendersTheMarkdownsBoldAndCodeAndKeepsUnpairedMarkers) {
  r::Report rep;
  rep.title = "t";
  rep.metrics_md =
      "**PID** and **adaptive <x>**\n\n| `kp` | a ** b |\n|---|---|\n| **1** | 2 |\n\nnote: 2 ** "
      "3\n";
  const std::string page = r::report_html(rep, false);
  EXPECT_NE(page.find("<p><strong>PID</strong> and <strong>adaptive &lt;x&gt;</strong></p>"),
            std::string::npos)
      << page;
  EXPECT_NE(page.find("<th><code>kp</code></th><th>a ** b</th>"), std::string::npos) << page;
  EXPECT_NE(page.find("<td><strong>1</strong></td>"), std::string::npos) << page;
  EXPECT_NE(page.find("<p>note: 2 ** 3</p>"), std::string::npos) << page;
  // A real one-controller report: its label is bold, never the markdown's asterisks.
  const r::Report one = r::build_report({PaperRuns()[0]}, Sizes(64, 48, 400, 300));
  const std::string html = r::report_html(one, false);
  EXPECT_EQ(html.find("**"), std::string::npos);
  EXPECT_NE(html.find("<strong>" + PaperRuns()[0].label + "</strong>"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// The plant's parts in the report (PLANT.md; issue 12): the thrust figure with thrusters, the
// pulse metrics with disturbance pulses, the measured attitude with sensors; nothing for the paper.

Config Scenario(const std::string& name, ControllerKind k, std::vector<std::string> sets = {}) {
  Config cfg = auvtune::io::load_config({AUVTUNE_SOURCE_DIR "/config", name, std::move(sets)});
  cfg.controller = k;
  return cfg;
}

// pool-realistic as shipped: thrusters, sensors, current (50 s, about half a second a run).
const std::vector<r::CapturedRun>& PoolRuns() {
  static const std::vector<r::CapturedRun> runs = {
      r::capture_run(Scenario("pool-realistic", ControllerKind::kPid)),
      r::capture_run(Scenario("pool-realistic", ControllerKind::kAdaptive))};
  return runs;
}

// disturbance-pulses as shipped: three 5 N m pulses of 0.2 s on roll, pitch, yaw; the paper's
// plant.
const std::vector<r::CapturedRun>& PulseRuns() {
  static const std::vector<r::CapturedRun> runs = {
      r::capture_run(Scenario("disturbance-pulses", ControllerKind::kPid)),
      r::capture_run(Scenario("disturbance-pulses", ControllerKind::kAdaptive))};
  return runs;
}

const r::ReportImage* FindImage(const r::Report& rep, const std::string& file) {
  for (const auto& f : rep.figures)
    if (f.file == file) return &f;
  return nullptr;
}

bool Near(r::Rgba a, r::Rgba b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

long CountColour(const r::Image& img, const r::PixelBox& box, r::Rgba c, int tol = 0) {
  long n = 0;
  for (int y = box.y0; y < box.y1; ++y)
    for (int x = box.x0; x < box.x1; ++x) n += Near(img.at(x, y), c, tol);
  return n;
}

// Share of pixels that are not the background: a blank or nearly blank picture fails.
double InkShare(const r::Image& img) {
  long n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += !Near(img.at(x, y), {255, 255, 255}, 8);
  return static_cast<double>(n) / (static_cast<double>(img.width) * img.height);
}

// Rows of the pulse table as report_markdown writes them, from RunMetrics::plant.
std::string PulseRowMd(const r::CapturedRun& run, const auvtune::engine::PulseMetrics& p) {
  char rec[32];
  if (p.recovery_s)
    std::snprintf(rec, sizeof rec, "%.3f", *p.recovery_s);
  else
    std::snprintf(rec, sizeof rec, "not recovered");
  char row[400];
  std::snprintf(row, sizeof row, "| P%d | %g to %g | (%g, %g, %g) | %s | %.3f | %.3f | %s | %.3f |",
                p.index + 1, p.t_start_s, p.t_end_s, p.torque_Nm.x(), p.torque_Nm.y(),
                p.torque_Nm.z(), run.label.c_str(), p.error_at_start_deg, p.peak_deviation_deg, rec,
                p.iae_deg_s);
  return row;
}

TEST(PlantReport, PaperRunHasNoPlantTraceSectionsOrFigures) {
  for (const auto& run : PaperRuns()) EXPECT_FALSE(run.plant_trace.has_value()) << run.label;
  const r::Report rep = r::build_report(PaperRuns(), Sizes(64, 36, 400, 300));
  EXPECT_TRUE(rep.plant_sections.empty());
  ASSERT_EQ(rep.figures.size(), 3u);
  EXPECT_EQ(rep.figures[0].caption, "Fig. 5: attitude against the setpoints (dashed)");
  const std::string md = r::report_markdown(rep), html = r::report_html(rep, false);
  for (const char* absent : {"Disturbance pulses", "Thrusters", "thrust-", "measured-attitude"}) {
    EXPECT_EQ(md.find(absent), std::string::npos) << absent;
    EXPECT_EQ(html.find(absent), std::string::npos) << absent;
  }
}

// A run that fits keeps every control sample in the plant trace too, on the trace's times.
TEST(PlantReport, CaptureKeepsTheThrustTorqueAndMeasurementOfEverySample) {
  const r::CapturedRun& run = PoolRuns().front();
  ASSERT_FALSE(run.fault) << *run.fault;
  ASSERT_TRUE(run.plant_trace.has_value());
  const r::PlantTrace& pt = *run.plant_trace;
  std::vector<auvtune::engine::ControlSample> samples;
  auvtune::engine::run_config(
      run.cfg, [&](const auvtune::engine::ControlSample& s) { samples.push_back(s); });
  ASSERT_EQ(samples.size(), static_cast<size_t>(run.samples));
  ASSERT_EQ(pt.t_s, run.trace.t_s);
  ASSERT_EQ(pt.t_s.size(), samples.size());
  const size_t n = run.cfg.plant.actuators.thrusters.size();
  ASSERT_EQ(n, 6u);
  ASSERT_EQ(pt.thrust_N.size(), n);
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(pt.thrust_min_N[i], run.cfg.plant.actuators.thrusters[i].min_N);
    EXPECT_EQ(pt.thrust_max_N[i], run.cfg.plant.actuators.thrusters[i].max_N);
  }
  ASSERT_TRUE(pt.sensors());
  double dem_roll = 0.0, ach_roll = 0.0, dem_pitch = 0.0, err = 0.0;
  for (size_t k = 0; k < samples.size(); k += 97) {
    const auto& s = samples[k];
    for (size_t i = 0; i < n; ++i) EXPECT_EQ(pt.thrust_N[i][k], s.plant.thrust_N[i]) << k;
    EXPECT_EQ(pt.tau_demanded_B_Nm[k], s.plant.tau_demanded_B_Nm) << k;
    EXPECT_EQ(pt.tau_achieved_B_Nm[k], s.plant.tau_achieved_B_Nm) << k;
    const Eigen::Vector3d measured = auvtune::engine::euler_zyx_from_quat(s.plant.measured.q_NB);
    EXPECT_NEAR(pt.euler_error_measured_rad[k].y(), measured.y() - s.euler_rad.y(), 1e-12);
  }
  for (size_t k = 0; k < pt.t_s.size(); ++k) {
    dem_roll = std::max(dem_roll, std::abs(pt.tau_demanded_B_Nm[k].x()));
    ach_roll = std::max(ach_roll, std::abs(pt.tau_achieved_B_Nm[k].x()));
    dem_pitch = std::max(dem_pitch, std::abs(pt.tau_demanded_B_Nm[k].y()));
    err = std::max(err, pt.euler_error_measured_rad[k].cwiseAbs().maxCoeff());
  }
  EXPECT_GT(dem_roll, 0.05) << "the controller asks for roll torque";
  EXPECT_LT(ach_roll, 1e-9) << "the default layout has no roll authority";
  EXPECT_GT(dem_pitch, 1.0);
  EXPECT_GT(err, 1e-4) << "sensor noise";
  EXPECT_LT(err, 0.05) << "0.1 deg noise and one sample of delay, wrapped";
}

// Whatever the run's length, the plant trace holds a bounded number of points and keeps a
// one-sample spike of thrust.
TEST(PlantReport, PlantTraceIsBoundedAndKeepsSpikes) {
  auvtune::engine::PlantConfig plant;
  plant.actuators.model = auvtune::engine::ActuatorModel::kThrusters;
  plant.sensors.enabled = true;
  r::PlantTraceDecimator d(plant);
  ASSERT_TRUE(d.active());
  EXPECT_EQ(d.channels(), 6u + 6u + 3u);
  auvtune::engine::ControlSample s;
  const size_t n = 300000, spike = 212345;
  for (size_t k = 0; k < n; ++k) {
    s.t_s = 1e-3 * k;
    for (size_t i = 0; i < 6; ++i) s.plant.thrust_N[i] = 10.0 * std::sin(1e-3 * k + i);
    if (k == spike) s.plant.thrust_N[3] = 49.5;
    s.plant.tau_demanded_B_Nm = Eigen::Vector3d(std::cos(1e-4 * k), 0, 0);
    d.add(s);
  }
  ASSERT_TRUE(d.decimator()->decimated());
  const r::PlantTrace tr = d.trace("long");
  EXPECT_NO_THROW(r::validate_plant_trace(tr));
  EXPECT_LE(tr.t_s.size(), d.decimator()->max_points());
  EXPECT_LE(tr.t_s.size(), 4 * r::SeriesDecimator::kMaxBuckets);
  const auto it = std::max_element(tr.thrust_N[3].begin(), tr.thrust_N[3].end());
  EXPECT_EQ(*it, 49.5);
  EXPECT_LE(std::abs(tr.t_s[it - tr.thrust_N[3].begin()] - 1e-3 * spike),
            1e-3 * d.decimator()->bucket_samples());
  EXPECT_FALSE(r::PlantTraceDecimator(auvtune::engine::PlantConfig{}).active())
      << "the paper's plant keeps nothing";
}

TEST(PlantReport, ThrustFigureShowsThrustLimitsAndTheMissingRollTorque) {
  const r::ReportOptions o = Sizes(64, 36, 900, 700);
  const r::Report rep = r::build_report(PoolRuns(), o);
  // Figs. 5-7, a thrust figure per run, the measured attitude.
  ASSERT_EQ(rep.figures.size(), 6u);
  for (const char* file : {"thrust-pid.png", "thrust-adaptive.png", "measured-attitude.png"}) {
    const r::ReportImage* f = FindImage(rep, file);
    ASSERT_NE(f, nullptr) << file;
    const r::Image img = r::decode_png(f->png);
    EXPECT_EQ(img.width, 900) << file;
    EXPECT_EQ(img.height, 700) << file;
    EXPECT_GT(InkShare(img), 0.02) << file << " is (nearly) blank";
  }
  EXPECT_NE(FindImage(rep, "thrust-pid.png")->caption.find("PID"), std::string::npos);

  // The report's picture is plot_thrust's, whose layout says where to look.
  r::PlotStyle st;
  st.width_px = o.figure_width_px;
  st.height_px = o.figure_height_px;
  const r::PlantTrace& pt = *PoolRuns().front().plant_trace;
  const r::Figure f = r::plot_thrust(pt, st);
  const r::Image png = r::decode_png(FindImage(rep, "thrust-pid.png")->png);
  EXPECT_EQ(png.rgba, f.image.rgba);
  ASSERT_EQ(f.panels.size(), 4u);
  const r::PanelGeometry& thrust = f.panels[0];
  // Each thruster's colour inside the thrust panel (its legend swatch gives the colour).
  ASSERT_EQ(f.legend.size(), 6u + 2u);
  // The default layout's horizontal thrusters work in symmetric pairs: a thruster hidden under
  // an earlier one with the same thrust is named so ("f3 = f1"); every other one shows.
  size_t shown = 0;
  for (size_t i = 0; i < 6; ++i) {
    const std::string name = "f" + std::to_string(i + 1);
    const std::string& label = f.legend[i].label;
    if (label == name) {
      ++shown;
      EXPECT_GT(CountColour(f.image, thrust.box(), f.legend[i].colour, 10), 20) << name;
      continue;
    }
    ASSERT_EQ(label.rfind(name + " = f", 0), 0u) << label;
    const size_t j = std::stoul(label.substr(name.size() + 4)) - 1;
    ASSERT_LT(j, i) << label;
    for (size_t k = 0; k < pt.t_s.size(); ++k)
      ASSERT_NEAR(pt.thrust_N[i][k], pt.thrust_N[j][k],
                  1e-9 * std::max(1.0, std::abs(pt.thrust_N[i][k])))
          << label << " at " << k;
  }
  EXPECT_GE(shown, 4u) << "the vertical pair and at least two horizontal thrusters differ";
  // The limits: dashed grey lines at +50 and -40 N, labelled in the margin.
  const r::Rgba limit = st.limit_colour;
  for (double l : {50.0, -40.0}) {
    const int y = static_cast<int>(std::floor(thrust.y_of(l)));
    // Thin and anti-aliased: grey, darker than the grid, in dashes along most of the panel.
    long on = 0;
    for (int x = thrust.x0_px; x < thrust.x1_px; ++x) {
      bool grey = false;
      for (int yy = y - 1; yy <= y + 1; ++yy) {
        const r::Rgba c = f.image.at(x, yy);
        grey = grey || (c.r == c.g && c.g == c.b && c.r <= 210 && c.r >= limit.r - 10);
      }
      on += grey;
    }
    EXPECT_GT(on, (thrust.x1_px - thrust.x0_px) / 2) << l << " N line";
  }
  bool plus50 = false, minus40 = false;
  for (const auto& t : f.texts) {
    plus50 = plus50 || t.text == "+50 N";
    minus40 = minus40 || t.text == "−40 N";
  }
  EXPECT_TRUE(plus50);
  EXPECT_TRUE(minus40);
  // Roll: achieved torque flat on zero (black), the demanded one (vermilion, dashed) off it.
  const r::PanelGeometry& roll = f.panels[1];
  const r::Rgba achieved = f.legend[7].colour, demanded = f.legend[6].colour;
  EXPECT_EQ(f.legend[6].label, "τ demanded");
  EXPECT_EQ(f.legend[7].label, "τ achieved");
  // Inside the frame's tick marks, which are black too.
  const int inset = 12;
  const int y0 = static_cast<int>(std::floor(roll.y_of(0.0)));
  // Pixels of a colour in a panel (inside the tick marks) more than 3 px away from the zero line.
  auto off_zero = [&](const r::PanelGeometry& p, int y_zero, const r::Rgba& colour) {
    long n = 0;
    for (int y = p.y0_px + inset; y < p.y1_px - inset; ++y)
      if (std::abs(y - y_zero) > 3)
        n += CountColour(f.image, {p.x0_px + inset, y, p.x1_px - inset, y + 1}, colour, 20);
    return n;
  };
  EXPECT_EQ(off_zero(roll, y0, achieved), 0) << "no roll torque is achieved";
  // The achieved line on zero along most of the panel: columns with a dark neutral (black
  // anti-aliased to grey, not the vermilion of the demand) pixel within a pixel of y(0). A 1 px
  // line between two pixel rows is two greys of about 60 and 90, neither within 20 of black, so
  // the test looks for darkness, not for the exact colour.
  long on_zero = 0;
  for (int x = roll.x0_px; x < roll.x1_px; ++x) {
    bool dark = false;
    for (int y = y0 - 1; y <= y0 + 1; ++y) {
      const r::Rgba c = f.image.at(x, y);
      const int lo = std::min({c.r, c.g, c.b}), hi = std::max({c.r, c.g, c.b});
      dark = dark || (hi - lo <= 20 && (c.r + c.g + c.b) / 3 < 128);
    }
    on_zero += dark;
  }
  EXPECT_GT(on_zero, (roll.x1_px - roll.x0_px) / 2);  // (the dashed demand covers it near 0)
  long off_zero_demanded = 0;
  for (int y = roll.y0_px; y < roll.y1_px; ++y)
    if (std::abs(y - y0) > 3)
      off_zero_demanded += CountColour(f.image, {roll.x0_px, y, roll.x1_px, y + 1}, demanded, 20);
  EXPECT_GT(off_zero_demanded, 20) << "roll torque is demanded";
  // Pitch, which the layout can produce: the achieved curve leaves zero.
  const r::PanelGeometry& pitch = f.panels[2];
  const int yp = static_cast<int>(std::floor(pitch.y_of(0.0)));
  const long pitch_off = off_zero(pitch, yp, achieved);
  // (mostly under the demanded curve, drawn over it where they agree)
  EXPECT_GT(pitch_off, 20) << "pitch torque is achieved";

  // The thrusters' section: rank, roll, and every share of RunMetrics::plant.
  ASSERT_EQ(rep.plant_sections.size(), 1u);
  EXPECT_EQ(rep.plant_sections[0].title, "Thrusters");
  const std::string md = r::report_markdown(rep), html = r::report_html(rep, false);
  EXPECT_NE(md.find("rank 5 of 6"), std::string::npos) << md;
  EXPECT_NE(md.find("roll torque K"), std::string::npos) << md;
  for (const auto& run : PoolRuns()) {
    const auto& m = run.metrics.plant;
    ASSERT_TRUE(m.thrusters);
    ASSERT_EQ(m.thruster_limit_share.size(), 6u);
    std::string row = "| " + run.label + " |";
    for (double v : m.thruster_limit_share) {
      char c[32];
      std::snprintf(c, sizeof c, " %.1f %% |", 100.0 * v);
      row += c;
    }
    char any[32];
    std::snprintf(any, sizeof any, " %.1f %% |", 100.0 * m.any_thruster_limit_share);
    row += any;
    EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md;
  }
  EXPECT_NE(html.find("<h2>Thrusters</h2>"), std::string::npos);
  EXPECT_NE(html.find("src=\"thrust-pid.png\""), std::string::npos);
  EXPECT_NE(md.find("(thrust-adaptive.png)"), std::string::npos);
}

TEST(PlantReport, PulseMetricsAreTabledPerControllerAndPulsesShadedOnFigFive) {
  const r::ReportOptions o = Sizes(64, 36, 900, 700);
  const r::Report rep = r::build_report(PulseRuns(), o);
  ASSERT_EQ(rep.figures.size(), 3u) << "no thrusters, no sensors: the paper's three";
  ASSERT_EQ(rep.plant_sections.size(), 1u);
  EXPECT_EQ(rep.plant_sections[0].title, "Disturbance pulses");
  const std::string md = r::report_markdown(rep), html = r::report_html(rep, false);
  size_t rows = 0;
  for (const auto& run : PulseRuns()) {
    ASSERT_FALSE(run.fault) << *run.fault;
    const auto& pulses = run.metrics.plant.pulses;
    ASSERT_EQ(pulses.size(), 3u);
    for (const auto& p : pulses) {
      EXPECT_GT(p.peak_deviation_deg, 0.01) << "a 5 N m pulse moves the vehicle";
      EXPECT_TRUE(p.complete);
      const std::string row = PulseRowMd(run, p);
      EXPECT_NE(md.find(row), std::string::npos) << row << "\n" << md;
      // The same numbers as HTML cells.
      char cells[256];
      std::snprintf(cells, sizeof cells, "<td>%s</td><td>%.3f</td><td>%.3f</td>", run.label.c_str(),
                    p.error_at_start_deg, p.peak_deviation_deg);
      EXPECT_NE(html.find(cells), std::string::npos) << cells;
      char iae[64];
      std::snprintf(iae, sizeof iae, "<td>%.3f</td></tr>", p.iae_deg_s);
      EXPECT_NE(html.find(iae), std::string::npos) << iae;
      ++rows;
    }
  }
  EXPECT_EQ(rows, 6u);
  EXPECT_EQ(std::count(md.begin(), md.end(), '\n') > 0, true);
  size_t md_rows = 0;
  for (size_t at = md.find("\n| P"); at != std::string::npos; at = md.find("\n| P", at + 1))
    ++md_rows;
  EXPECT_EQ(md_rows, 6u) << "three pulses, two controllers";
  EXPECT_NE(html.find("<h2>Disturbance pulses</h2>"), std::string::npos);

  // Fig. 5 shades each pulse: plot_attitude with the pulses marked is the report's picture.
  const r::ReportImage* fig5 = FindImage(rep, "fig5-attitude.png");
  ASSERT_NE(fig5, nullptr);
  EXPECT_NE(fig5->caption.find("pulses P1 to P3"), std::string::npos) << fig5->caption;
  r::PlotStyle st;
  st.width_px = o.figure_width_px;
  st.height_px = o.figure_height_px;
  std::vector<r::TimeSpan> marks;
  for (const auto& p : PulseRuns().front().cfg.plant.disturbance.pulses)
    marks.push_back({p.t_start_s, p.t_end_s, "P" + std::to_string(marks.size() + 1)});
  const r::Figure f =
      r::plot_attitude_marked({PulseRuns()[0].trace, PulseRuns()[1].trace}, st, marks);
  EXPECT_EQ(r::decode_png(fig5->png).rgba, f.image.rgba);
  for (const auto& g : f.panels)
    for (const auto& m : marks) {
      // The span's columns are shaded (but where the curves cross them), nothing a second before.
      const int x0 = static_cast<int>(std::floor(g.x_of(m.t0_s)));
      const int x1 = static_cast<int>(std::floor(g.x_of(m.t1_s)));
      ASSERT_GE(x1 - x0, 3);
      const r::PixelBox span{x0 + 1, g.y0_px, x1, g.y1_px};
      EXPECT_GT(CountColour(f.image, span, st.span_colour, 0),
                (span.x1 - span.x0) * (span.y1 - span.y0) / 2)
          << m.label;
      const int away = static_cast<int>(std::floor(g.x_of(m.t0_s - 1.0)));
      EXPECT_EQ(CountColour(f.image, {away, g.y0_px, away + 1, g.y1_px}, st.span_colour, 0), 0);
    }
  for (const auto& m : marks) {
    bool labelled = false;
    for (const auto& t : f.texts) labelled = labelled || t.text == m.label;
    EXPECT_TRUE(labelled) << m.label;
  }
  // Without marks it is the paper's figure: no shading at all.
  const r::Figure plain = r::plot_attitude({PulseRuns()[0].trace, PulseRuns()[1].trace}, st);
  EXPECT_EQ(
      CountColour(plain.image, {0, 0, plain.image.width, plain.image.height}, st.span_colour, 0),
      0);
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

TEST(ReportCommand, PlantScenariosGetTheirFiguresAndTables) {
  TempDir tmp;
  const fs::path pool = tmp.path() / "pool";
  Outcome o = RunCli(
      tmp, "report --scenario pool-realistic --controllers pid --out '" + pool.string() + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("5 figures"), std::string::npos) << o.out;
  for (const char* f : {"thrust-pid.png", "measured-attitude.png"}) {
    ASSERT_TRUE(fs::exists(pool / f)) << f;
    EXPECT_GT(InkShare(r::read_png(pool / f)), 0.02) << f;
  }
  EXPECT_NE(ReadFile(pool / "report.md").find("## Thrusters"), std::string::npos);
  const fs::path pulses = tmp.path() / "pulses";
  o = RunCli(tmp, "report --scenario disturbance-pulses --out '" + pulses.string() + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("3 figures, 0 snapshots"), std::string::npos) << o.out;
  const std::string md = ReadFile(pulses / "report.md");
  EXPECT_NE(md.find("## Disturbance pulses"), std::string::npos) << md;
  EXPECT_EQ(md.find("thrust-"), std::string::npos);
  EXPECT_FALSE(fs::exists(pulses / "thrust-pid.png"));
}

// ---------------------------------------------------------------------------------------------
// The tuning section (issue 13): a real small tune made with the binary, then its report.

// A Pareto tune of the PID on one 20-degree step of 3 s: the two anchors and one point between,
// each of 20 evaluations (seconds in all). The tests below share it.
const fs::path& SmallParetoTune() {
  static TempDir dir;
  static const fs::path tune = [] {
    const fs::path spec = dir.path() / "small-pareto.json";
    std::ofstream(spec) << R"J({
      "name": "small-pareto", "controller": "pid",
      "set": {"scenario.duration": 3, "scenario.schedule": [{"t": 0}, {"t": 0.5, "theta_deg": 20}]},
      "parameters": [
        {"path": "controllers.pid.kp", "min": 1, "max": 2000, "log": true},
        {"path": "controllers.pid.kd", "min": 1, "max": 500, "log": true}],
      "scenarios": ["paper-table4"],
      "objective": [
        {"metric": "steps.settling_2pct_s", "reduce": "mean", "penalty": 5.0},
        {"metric": "run.control_energy_N2m2s", "weight": 1e-4}],
      "pareto": {"minimise": "mean(steps.settling_2pct_s)", "limit": "run.control_energy_N2m2s",
                 "points": 3},
      "optimizer": {"budget": 20, "seed": 3}})J";
    const fs::path out = dir.path() / "tune";
    const Outcome o = RunCli(dir, "tune '" + spec.string() + "' --jobs 2 --out '" + out.string() + "'");
    EXPECT_EQ(o.status, 0) << o.err;
    return out;
  }();
  return tune;
}

// convergence.csv as the tuner wrote it: per evaluation, feasible and the best so far.
struct ConvergenceRow {
  bool has_objective = false, feasible = false;
};
std::vector<ConvergenceRow> ReadConvergence(const fs::path& dir) {
  std::istringstream in(ReadFile(dir / "convergence.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<ConvergenceRow> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) c.push_back(cell);
    rows.push_back({c.size() > 3 && !c[3].empty(), c.size() > 4 && c[4] == "1"});
  }
  return rows;
}

// The cells of the markdown row whose first cell is `first`.
std::optional<std::vector<std::string>> MdRow(const std::string& md, const std::string& first) {
  std::istringstream in(md);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| " + first + " |", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ls(line.substr(1));
    for (std::string cell; std::getline(ls, cell, '|');) {
      const size_t a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    return cells;
  }
  return std::nullopt;
}

// The table prints 6 significant digits: equal to best.json's number at that precision.
void ExpectCellIs(const std::optional<std::vector<std::string>>& row, size_t col, double v,
                  const std::string& what) {
  ASSERT_TRUE(row && row->size() > col) << what;
  const double cell = std::stod((*row)[col]);
  EXPECT_LE(std::abs(cell - v), 5e-6 * std::abs(v) + 1e-300) << what << ": " << (*row)[col] << " vs " << v;
}

TEST(TuneReport, ReportWithTuneHasTheSectionFiguresAndBestJsonsNumbers) {
  const fs::path& tune = SmallParetoTune();
  ASSERT_TRUE(fs::exists(tune / "best.json") && fs::exists(tune / "pareto.csv"));
  TempDir tmp;
  const fs::path out = tmp.path() / "rep";
  const Outcome o = RunCli(
      tmp, "report --scenario paper-table4 --controllers pid --set scenario.duration=3 "
           "--set 'scenario.schedule=[{\"t\": 0}, {\"t\": 0.5, \"theta_deg\": 20}]' --tune '" +
               tune.string() + "' --out '" + out.string() + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("2 tuning figures"), std::string::npos) << o.out;
  for (const char* f : {"tune-convergence.png", "tune-pareto.png"}) {
    ASSERT_TRUE(fs::exists(out / f)) << f;
    const r::Image img = r::read_png(out / f);  // throws if it is not a PNG
    EXPECT_EQ(img.width, 1200) << f;
    EXPECT_EQ(img.height, 700) << f;
    EXPECT_GT(InkShare(img), 0.01) << f << " is (nearly) blank";
  }
  const std::string md = ReadFile(out / "report.md");
  EXPECT_NE(md.find("## Tuning: small-pareto"), std::string::npos) << md;
  EXPECT_NE(md.find("](tune-pareto.png)"), std::string::npos);
  EXPECT_NE(ReadFile(out / "index.html").find("<h2>Tuning: small-pareto</h2>"), std::string::npos);

  const auto best = auvtune::io::parse_json_file(tune / "best.json");
  ASSERT_TRUE(best);
  const auvtune::io::Json& b = *best;
  const auvtune::io::Json& s = b["start"];
  ExpectCellIs(MdRow(md, "objective"), 1, s["objective"].get<double>(), "start objective");
  ExpectCellIs(MdRow(md, "objective"), 2, b["objective"].get<double>(), "best objective");
  // A gain is three numbers (one per axis) even when tuned as one: a row per component.
  for (const char* p : {"controllers.pid.kp", "controllers.pid.kd"}) {
    ASSERT_TRUE(b["parameters"][p].is_array()) << p;
    for (size_t k = 0; k < b["parameters"][p].size(); ++k) {
      const std::string row = std::string(p) + "[" + std::to_string(k) + "]";
      ExpectCellIs(MdRow(md, row), 1, s["parameters"][p][k].get<double>(), "start " + row);
      ExpectCellIs(MdRow(md, row), 2, b["parameters"][p][k].get<double>(), "best " + row);
    }
  }
  for (auto it = b["terms"].begin(); it != b["terms"].end(); ++it)
    ExpectCellIs(MdRow(md, "term " + it.key()), 2, it.value().get<double>(), it.key());
  ExpectCellIs(MdRow(md, "cost on paper-table4 (weight 1)"), 2,
               b["scenarios"][0]["cost"].get<double>(), "scenario cost");
  // The front's rows, against pareto.csv's.
  const r::TuneFolder folder = r::read_tune_folder(tune);
  ASSERT_EQ(folder.pareto.size(), 3u);
  for (const auto& row : folder.pareto) {
    const auto cells = MdRow(md, "P" + std::to_string(row.point));
    ExpectCellIs(cells, 3, row.minimised, "front minimised");
    ExpectCellIs(cells, 4, row.limited, "front limited");
  }
}

TEST(TuneReport, FiguresPlotEveryEvaluationAndTheFrontWhereTheFilesSay) {
  const r::TuneFolder t = r::read_tune_folder(SmallParetoTune());
  const std::vector<ConvergenceRow> conv = ReadConvergence(SmallParetoTune());
  ASSERT_EQ(t.evaluations.size(), conv.size()) << "every line of evaluations.jsonl, once";
  // 3 points x 20 evaluations at most (a local polish may stop early on its tolerance).
  ASSERT_LE(conv.size(), 60u);
  ASSERT_GT(conv.size(), 40u);
  r::PlotStyle style;
  style.width_px = 900;
  style.height_px = 600;
  const r::Chart c = r::plot_tune_convergence(t, style);
  EXPECT_EQ(c.figure.image.width, 900);
  size_t feasible = 0, infeasible = 0, improvements = 0;
  std::optional<double> so_far;
  for (size_t i = 0; i < conv.size(); ++i) {
    if (!conv[i].has_objective) continue;
    (conv[i].feasible ? feasible : infeasible)++;
    const auto& e = t.evaluations[i];
    if (e.feasible && (!so_far || *e.objective < *so_far)) so_far = e.objective, ++improvements;
  }
  ASSERT_FALSE(c.points.empty());
  // The series: feasible points first, then the infeasible if any, the best so far last.
  EXPECT_EQ(c.points.front().size(), feasible);
  if (infeasible > 0) {
    EXPECT_EQ(c.points[1].size(), infeasible);
  }
  const auto& line = c.points.back();
  EXPECT_EQ(line.size(), improvements + (t.evaluations.back().objective == so_far ? 0 : 1));
  // Drawn last: every vertex of the best-so-far line is in its colour, at the place the axis maps
  // the best objective to.
  for (const auto& p : line)
    EXPECT_TRUE(c.figure.image.at(int(p.x), int(p.y)) == r::kBestSoFarColour) << p.x << ", " << p.y;
  const r::PointPx last = c.pixel_of(double(conv.size()), *so_far);
  EXPECT_NEAR(line.back().x, last.x, 1e-9);
  EXPECT_NEAR(line.back().y, last.y, 1e-9);

  const r::Chart f = r::plot_tune_pareto(t, style);
  size_t front = 0;
  for (const auto& row : t.pareto) front += row.non_dominated;
  ASSERT_GE(front, 1u);
  EXPECT_EQ(f.points.front().size(), front);
  EXPECT_EQ(f.points.size(), front == t.pareto.size() ? 1u : 2u);
  for (const auto& row : t.pareto) {
    if (!row.non_dominated) continue;
    const r::PointPx p = f.pixel_of(row.limited, row.minimised);
    EXPECT_TRUE(f.figure.image.at(int(p.x), int(p.y)) == r::kFrontColour) << "P" << row.point;
  }
}

TEST(TuneReport, UnfinishedTuneStillGetsItsConvergenceAndSaysSo) {
  TempDir tmp;
  const fs::path copy = tmp.path() / "tune";
  fs::create_directories(copy);
  for (const char* f : {"plan.json", "evaluations.jsonl"}) fs::copy_file(SmallParetoTune() / f, copy / f);
  const r::FigureSection sec = r::build_tune_section(copy);
  EXPECT_NE(sec.md.find("unfinished"), std::string::npos) << sec.md;
  ASSERT_EQ(sec.figures.size(), 1u);
  EXPECT_EQ(sec.figures[0].file, "tune-convergence.png");
  EXPECT_EQ(r::decode_png(sec.figures[0].png).height, 700);
}

TEST(TuneReport, AFolderThatIsNotATuneIsRefusedNamingTune) {
  TempDir tmp;
  const fs::path not_tune = tmp.path() / "plain";
  fs::create_directories(not_tune);
  const fs::path sweep_like = tmp.path() / "sweep";
  fs::create_directories(sweep_like);
  std::ofstream(sweep_like / "plan.json") << R"({"format": "auvtune-sweep/1"})";
  const fs::path garbage = tmp.path() / "garbage";
  fs::create_directories(garbage);
  std::ofstream(garbage / "plan.json") << "{not json";
  for (const fs::path& dir : {not_tune, sweep_like, garbage, tmp.path() / "missing"}) {
    const fs::path out = tmp.path() / "never";
    const Outcome o = RunCli(tmp, "report --scenario paper-table4 --tune '" + dir.string() +
                                      "' --out '" + out.string() + "'");
    EXPECT_EQ(o.status, 2) << dir << ": " << o.err;
    EXPECT_NE(o.err.find("--tune " + dir.string()), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("auvtune-tune/1"), std::string::npos) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << "one line: " << o.err;
    EXPECT_FALSE(fs::exists(out)) << dir;
  }
}


// The report's linear-analysis section (issue 14): its tables, and the poles and loop curves
// drawn where the analysis says.
TEST(AnalysisReport, SectionHasThePolesMarginsAndFiguresWhereTheNumbersSay) {
  auvtune::engine::Config cfg;
  const auto a = r::report_analysis(cfg);
  const r::FigureSection sec = r::build_analysis_section(a);
  EXPECT_EQ(sec.title, "Linear analysis: pid");
  for (const char* axis : {"| roll |", "| pitch |", "| yaw |"}) EXPECT_NE(sec.md.find(axis), std::string::npos) << axis;
  EXPECT_NE(sec.md.find(" integrator |"), std::string::npos) << sec.md;  // the PID's slow roots
  ASSERT_EQ(sec.figures.size(), 3u);
  const auto figs = r::analysis_figures(a);
  for (const auto& f : figs) {
    EXPECT_GT(InkShare(f.chart.figure.image), 0.02) << f.name;
    if (f.name == "poles_slow" || f.name == "poles") {
      // A cross in the pole colour at each pole drawn (both members of a pair).
      ASSERT_FALSE(f.chart.points.empty());
      const auto& drawn = f.chart.points.back();
      ASSERT_FALSE(drawn.empty()) << f.name;
      for (const auto& p : drawn) {
        const int x = static_cast<int>(p.x), y = static_cast<int>(p.y);
        EXPECT_GT(CountColour(f.chart.figure.image, {x - 6, y - 6, x + 7, y + 7}, {200, 0, 0}, 30), 4)
            << f.name << " at " << x << ", " << y;
      }
    }
    if (f.name == "bode_magnitude") {
      // The yaw curve (drawn last) passes through its own samples.
      const auto& yaw = a.axes[2];
      for (size_t k = 0; k < yaw.w_radps.size(); k += 50) {
        const auto p = f.chart.pixel_of(yaw.w_radps[k], yaw.magnitude_db[k]);
        const int x = static_cast<int>(p.x), y = static_cast<int>(p.y);
        EXPECT_GT(CountColour(f.chart.figure.image, {x - 3, y - 3, x + 4, y + 4}, r::kAxisColours[2], 40), 0)
            << "yaw at w = " << yaw.w_radps[k];
      }
    }
  }
}

}  // namespace
