// render/plot: the paper's figures as PNGs. The tests read the pixels back and hold them against
// the data-to-pixel mapping each figure reports (Figure::panels), so a curve drawn in the wrong
// place, a missing label or a lost limit line fails here.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <random>

#include "io/config_json.hpp"
#include "plot/chart.hpp"
#include "plot/plot.hpp"
#include "runner.hpp"

namespace auvtune::render {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A synthetic run: pitch a sine of `amp_deg` with period 10 s, roll and yaw small sines, the
// setpoint 0 everywhere, rates and moments as scaled sines. n samples over [0, duration].
RunTrace sine_trace(std::string label, int n = 2000, double duration_s = 20.0,
                    double amp_deg = 30.0, double phase = 0.0) {
  RunTrace tr;
  tr.label = std::move(label);
  for (int i = 0; i < n; ++i) {
    const double t = duration_s * i / (n - 1);
    const double w = 2 * std::numbers::pi * t / 10.0 + phase;
    tr.t_s.push_back(t);
    tr.euler_rad.push_back(
        Eigen::Vector3d(5 * std::sin(w), amp_deg * std::sin(w), 10 * std::cos(w)) * kDeg);
    tr.euler_d_rad.push_back(Eigen::Vector3d::Zero());
    tr.w_B_radps.push_back(
        Eigen::Vector3d(0.2 * std::sin(w), 0.5 * std::cos(w), -0.3 * std::sin(w)));
    tr.tau_B_Nm.push_back(Eigen::Vector3d(40 * std::sin(w), 60 * std::sin(w), -20 * std::cos(w)));
  }
  return tr;
}

engine::Config paper(engine::ControllerKind kind) {
  engine::Config c =
      io::load_config({std::string(AUVTUNE_SOURCE_DIR) + "/config", "paper-table4", {}});
  c.controller = kind;
  return c;
}

RunTrace paper_trace(engine::ControllerKind kind, std::string label) {
  const engine::Config cfg = paper(kind);
  std::vector<engine::ControlSample> samples;
  const auto r =
      engine::run_config(cfg, [&](const engine::ControlSample& s) { samples.push_back(s); });
  EXPECT_FALSE(r.fault);
  return trace_from_samples(std::move(label), samples, cfg.controllers.torque_limit_Nm);
}

int channel_diff(Rgba a, Rgba b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}
bool is_colour(const Image& img, int x, int y, Rgba c, int tol = 0) {
  return img.contains(x, y) && channel_diff(img.at(x, y), c) <= tol;
}
bool dark(Rgba c) { return c.r < 110 && c.g < 110 && c.b < 110; }

// Is `c` within `r` px of (x, y)?
bool colour_near(const Image& img, int x, int y, Rgba c, int r, int tol = 0) {
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (is_colour(img, x + dx, y + dy, c, tol)) return true;
  return false;
}

long count_colour(const Image& img, const PixelBox& box, Rgba c, int tol = 0) {
  long n = 0;
  for (int y = box.y0; y < box.y1; ++y)
    for (int x = box.x0; x < box.x1; ++x) n += is_colour(img, x, y, c, tol);
  return n;
}

long count_dark(const Image& img, const PixelBox& box) {
  long n = 0;
  for (int y = std::max(0, box.y0); y < std::min(img.height, box.y1); ++y)
    for (int x = std::max(0, box.x0); x < std::min(img.width, box.x1); ++x) n += dark(img.at(x, y));
  return n;
}

void save(const Figure& f, const std::string& name) {
  std::filesystem::create_directories(AUVTUNE_PLOT_OUT_DIR);
  write_png(std::filesystem::path(AUVTUNE_PLOT_OUT_DIR) / name, f.image);
}

const PlotStyle kStyle;
const Rgba kRun0 = kStyle.run_colours[0];
const Rgba kRun1 = kStyle.run_colours[1];

// ---------------------------------------------------------------------------------------------

TEST(Trace, FromSamplesCopiesEveryField) {
  std::vector<engine::ControlSample> s(3);
  for (int i = 0; i < 3; ++i) {
    s[i].t_s = 0.001 * i;
    s[i].euler_rad = Eigen::Vector3d(i, 0, 0);
    s[i].euler_d_rad = Eigen::Vector3d(0, i, 0);
    s[i].x.w_B_radps = Eigen::Vector3d(0, 0, i);
    s[i].tau_B_Nm = Eigen::Vector3d(i, i, i);
  }
  const RunTrace tr = trace_from_samples("PID", s, 42.0);
  ASSERT_EQ(tr.t_s.size(), 3u);
  EXPECT_EQ(tr.label, "PID");
  EXPECT_EQ(tr.torque_limit_Nm, 42.0);
  EXPECT_EQ(tr.t_s[2], 0.002);
  EXPECT_EQ(tr.euler_rad[2].x(), 2.0);
  EXPECT_EQ(tr.euler_d_rad[2].y(), 2.0);
  EXPECT_EQ(tr.w_B_radps[2].z(), 2.0);
  EXPECT_EQ(tr.tau_B_Nm[1], Eigen::Vector3d(1, 1, 1));
}

// ---------------------------------------------------------------------------------------------
// TraceDecimator: a trace of any length in bounded memory, peaks kept

// A smooth run of n samples at 1 kHz, tau_y = `spike` at one sample and tau_z = -`spike` at
// another; `wobble` scales what differs between two controllers (not the setpoint).
struct Synthetic {
  std::size_t spike_y = 0, spike_z = 0;
  double spike = 0.0, wobble = 1.0;
  void sample(std::size_t i, double& t, Eigen::Vector3d& e, Eigen::Vector3d& ed, Eigen::Vector3d& w,
              Eigen::Vector3d& tau) const {
    t = i * 1e-3;
    const double a = 2 * std::numbers::pi * t / 37.0;
    ed = Eigen::Vector3d(0.0, std::floor(t / 5.0) * 0.01, -0.2);  // a staircase schedule
    e = ed + wobble * Eigen::Vector3d(0.01 * std::sin(7 * a), 0.1 * std::sin(a), 0.05 * std::cos(a));
    w = wobble * Eigen::Vector3d(0.2 * std::sin(3 * a), 0.3 * std::cos(a), -0.1 * std::sin(a));
    tau = wobble * Eigen::Vector3d(20 * std::sin(a), 30 * std::cos(2 * a), -25 * std::sin(5 * a));
    if (i == spike_y) tau.y() = spike;
    if (i == spike_z) tau.z() = -spike;
  }
  void feed(TraceDecimator& d, std::size_t n) const {
    for (std::size_t i = d.samples(); i < n; ++i) {
      double t;
      Eigen::Vector3d e, ed, w, tau;
      sample(i, t, e, ed, w, tau);
      d.add(t, e, ed, w, tau);
    }
  }
  RunTrace whole(std::size_t n) const {
    TraceDecimator d(n);
    feed(d, n);
    return d.trace("whole");
  }
};

TEST(Trace, DecimatorKeepsARunThatFitsWhole) {
  std::vector<engine::ControlSample> s(1000);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s[i].t_s = 1e-3 * i;
    s[i].euler_rad = Eigen::Vector3d(std::sin(0.01 * i), i, -1.0 * i);
    s[i].euler_d_rad = Eigen::Vector3d(0, 0.5 * i, 0);
    s[i].x.w_B_radps = Eigen::Vector3d(0, 0, std::cos(0.02 * i));
    s[i].tau_B_Nm = Eigen::Vector3d(i % 7, i % 3, -(i % 5));
  }
  TraceDecimator d(1000, 8);
  for (const auto& x : s) d.add(x);
  EXPECT_FALSE(d.decimated());
  EXPECT_EQ(d.points(), 1000u);
  const RunTrace a = d.trace("PID", 42.0), b = trace_from_samples("PID", s, 42.0);
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.torque_limit_Nm, 42.0);
  EXPECT_EQ(a.t_s, b.t_s);
  EXPECT_EQ(a.euler_rad, b.euler_rad);
  EXPECT_EQ(a.euler_d_rad, b.euler_d_rad);
  EXPECT_EQ(a.w_B_radps, b.w_B_radps);
  EXPECT_EQ(a.tau_B_Nm, b.tau_B_Nm);
  // One more sample and it keeps buckets instead: 1001 samples in at most 8 of them.
  d.add(s.back());
  EXPECT_TRUE(d.decimated());
  EXPECT_LE(d.points(), 4u * 8u);
  EXPECT_EQ(d.bucket_samples(), 128u);
}

// The stored points stay under max_points() from 65,536 samples to 4 million (66 min at 1 kHz;
// 1e5 s would be 1e8), and the one-sample spikes come through at their height and time.
TEST(Trace, DecimatorIsBoundedWhateverTheLengthAndKeepsSpikes) {
  Synthetic syn;
  syn.spike_y = 2345678;
  syn.spike_z = 3141592;
  syn.spike = 40.0;  // past every other value of either channel
  TraceDecimator d;
  const std::size_t bound = d.max_points();
  EXPECT_EQ(bound, TraceDecimator::kWholeSamples);
  double hi_y = -INFINITY, lo_z = INFINITY, lo_p = INFINITY, hi_p = -INFINITY;
  for (std::size_t n : {std::size_t{65536}, std::size_t{65537}, std::size_t{300000},
                        std::size_t{1000000}, std::size_t{4000000}}) {
    for (std::size_t i = d.samples(); i < n; ++i) {
      double t;
      Eigen::Vector3d e, ed, w, tau;
      syn.sample(i, t, e, ed, w, tau);
      d.add(t, e, ed, w, tau);
      hi_y = std::max(hi_y, tau.y());
      lo_z = std::min(lo_z, tau.z());
      lo_p = std::min(lo_p, e.y());
      hi_p = std::max(hi_p, e.y());
    }
    ASSERT_EQ(d.samples(), n);
    EXPECT_LE(d.points(), bound) << n;
    EXPECT_EQ(d.decimated(), n > TraceDecimator::kWholeSamples) << n;
    if (d.decimated()) {
      EXPECT_LE(d.points(), 4 * TraceDecimator::kMaxBuckets) << n;
      EXPECT_GE(d.points(), 2 * TraceDecimator::kMaxBuckets) << "thousands of points per curve";
    }
  }
  const RunTrace tr = d.trace("long");
  EXPECT_NO_THROW(validate_trace(tr));
  ASSERT_EQ(tr.t_s.size(), d.points());
  EXPECT_EQ(tr.t_s.front(), 0.0);
  EXPECT_DOUBLE_EQ(tr.t_s.back(), 3999.999);
  // Every extreme of the run is in the trace, at its value, within a bucket of its time.
  const double bucket_s = d.bucket_samples() * 1e-3;
  std::size_t at_y = 0, at_z = 0;
  double got_hi_y = -INFINITY, got_lo_z = INFINITY, got_lo_p = INFINITY, got_hi_p = -INFINITY;
  for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
    if (tr.tau_B_Nm[i].y() > got_hi_y) got_hi_y = tr.tau_B_Nm[i].y(), at_y = i;
    if (tr.tau_B_Nm[i].z() < got_lo_z) got_lo_z = tr.tau_B_Nm[i].z(), at_z = i;
    got_lo_p = std::min(got_lo_p, tr.euler_rad[i].y());
    got_hi_p = std::max(got_hi_p, tr.euler_rad[i].y());
  }
  EXPECT_EQ(got_hi_y, hi_y);
  EXPECT_EQ(got_lo_z, lo_z);
  EXPECT_EQ(hi_y, 40.0) << "the spike is the maximum";
  EXPECT_EQ(lo_z, -40.0);
  EXPECT_EQ(got_lo_p, lo_p);
  EXPECT_EQ(got_hi_p, hi_p);
  EXPECT_LE(std::abs(tr.t_s[at_y] - syn.spike_y * 1e-3), bucket_s);
  EXPECT_LE(std::abs(tr.t_s[at_z] - syn.spike_z * 1e-3), bucket_s);
}

// The points' times come from the sample times alone, so two controllers flying one schedule
// share t_s and the setpoint series, and Fig. 5 draws "desired" once, as for short runs.
TEST(Trace, DecimatedRunsOfOneScheduleShareTimesAndSetpoint) {
  Synthetic a, b;
  b.wobble = -0.7;
  b.spike_y = 123456;
  b.spike = 30.0;
  TraceDecimator da, db;
  a.feed(da, 250000);
  b.feed(db, 250000);
  const RunTrace ta = da.trace("PID"), tb = db.trace("adaptive");
  ASSERT_TRUE(da.decimated());
  EXPECT_EQ(ta.t_s, tb.t_s);
  EXPECT_EQ(ta.euler_d_rad, tb.euler_d_rad);
  EXPECT_NE(ta.euler_rad, tb.euler_rad);
  PlotStyle st;
  st.width_px = 600;
  st.height_px = 450;
  const Figure f = plot_attitude({ta, tb}, st);
  ASSERT_EQ(f.legend.size(), 3u);
  EXPECT_EQ(f.legend[2].label, "desired");
}

// A non-finite value leaves a gap in its bucket (both extremes NaN), as a non-finite sample
// does in the figure; the bucket's first and last samples and the other channels are kept.
TEST(Trace, DecimatorLeavesAGapForANonFiniteValue) {
  TraceDecimator d(0, 4);
  for (int i = 0; i < 64; ++i) {
    const double roll = i == 20 ? NAN : 0.01 * i;
    d.add(i * 1e-3, Eigen::Vector3d(roll, 0, 0), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
          Eigen::Vector3d(i, 0, 0));
  }
  ASSERT_EQ(d.bucket_samples(), 16u);  // 4 buckets of 16
  const RunTrace tr = d.trace("x");
  ASSERT_EQ(tr.t_s.size(), 16u);
  EXPECT_EQ(tr.euler_rad[4].x(), 0.01 * 16);  // bucket 1: first
  EXPECT_TRUE(std::isnan(tr.euler_rad[5].x()));
  EXPECT_TRUE(std::isnan(tr.euler_rad[6].x()));
  EXPECT_EQ(tr.euler_rad[7].x(), 0.01 * 31);  // last
  EXPECT_EQ(tr.tau_B_Nm[5].x(), 16.0);   // the other channel: its extremes, in order
  EXPECT_EQ(tr.tau_B_Nm[6].x(), 31.0);
  EXPECT_NO_THROW(validate_trace(tr));
  EXPECT_NO_THROW(plot_attitude({tr}));
}

// Fig. 7 of a 300,000-sample run drawn from every sample and from the decimated trace: the same
// picture but for anti-aliasing, and the spike at its height.
TEST(Trace, DecimatedTraceDrawsLikeEverySample) {
  Synthetic syn;
  syn.spike_y = 187654;
  syn.spike = 35.0;
  const std::size_t n = 300000;
  TraceDecimator d;
  syn.feed(d, n);
  ASSERT_TRUE(d.decimated());
  const Figure full = plot_moments({syn.whole(n)});
  const Figure reduced = plot_moments({d.trace("whole")});
  const ImageDiff diff = compare_images(full.image, reduced.image, 64);
  EXPECT_LT(diff.mean_abs, 0.5);
  EXPECT_LT(diff.share_over_tolerance, 0.005);
  const PanelGeometry& g = reduced.panels[1];  // tau_y
  const int x = static_cast<int>(std::floor(g.x_of(syn.spike_y * 1e-3)));
  const int y = static_cast<int>(std::floor(g.y_of(35.0)));
  EXPECT_TRUE(colour_near(full.image, x, y, kRun0, 2));
  EXPECT_TRUE(colour_near(reduced.image, x, y, kRun0, 2)) << "the spike is drawn";
}

TEST(Axis, TicksStepOneTwoFive) {
  struct Case {
    double lo, hi;
    int max_count;
    double step;
  };
  for (const Case& c :
       {Case{0, 50, 16, 5}, Case{-55, 55, 5, 50}, Case{-55, 55, 6, 20}, Case{-0.33, 0.33, 5, 0.2},
        Case{0, 1, 10, 0.1}, Case{-1.05, 1.05, 4, 1}, Case{-2.0e-3, 7.0e-3, 5, 2e-3}}) {
    const Ticks t = nice_ticks(c.lo, c.hi, c.max_count);
    EXPECT_NEAR(t.step, c.step, 1e-12 * c.step) << c.lo << " " << c.hi;
    ASSERT_FALSE(t.values.empty());
    EXPECT_LE(static_cast<int>(t.values.size()) - 1, c.max_count);
    EXPECT_GE(t.values.front(), c.lo - 1e-12);
    EXPECT_LE(t.values.back(), c.hi + 1e-12);
    const double mantissa = t.step / std::pow(10.0, std::floor(std::log10(t.step) + 1e-9));
    EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
                std::abs(mantissa - 5) < 1e-9)
        << t.step;
  }
  EXPECT_TRUE(nice_ticks(1, 1, 5).values.empty());
  EXPECT_TRUE(nice_ticks(0, INFINITY, 5).values.empty());
  EXPECT_EQ(format_tick(-20, 0), "\u221220");
  EXPECT_EQ(format_tick(-1e-17, 1), "0.0");
  EXPECT_EQ(format_tick(0.2, 1), "0.2");
}

TEST(Axis, DecimationKeepsSpikesWithAtMostFourPointsPerColumn) {
  PanelGeometry g{100, 1100, 50, 350, 0.0, 50.0, -1.0, 1.0};
  std::vector<double> t(50001), v(50001);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = i * 1e-3;
    v[i] = 0.5 * std::sin(t[i]);
  }
  v[31234] = 0.95;  // one-sample spike
  const auto lines = decimate_columns(t, v, g);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_LE(lines[0].size(), 4u * 1001u);
  bool spike = false;
  for (const PointPx& p : lines[0]) spike = spike || std::abs(p.y - g.y_of(0.95)) < 1e-9;
  EXPECT_TRUE(spike);
  // A NaN splits the curve.
  v[20000] = NAN;
  EXPECT_EQ(decimate_columns(t, v, g).size(), 2u);
}

// The reduction to four points per column changes the picture by no more than anti-aliasing
// noise: a noisy 50,000-sample curve with spikes, drawn whole and decimated.
TEST(Axis, DecimatedCurveDrawsLikeEverySample) {
  const PanelGeometry g{40, 1040, 20, 280, 0.0, 50.0, -1.6, 1.6};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<double> t(50001), v(50001);
  for (std::size_t i = 0; i < t.size(); ++i) {
    t[i] = i * 1e-3;
    v[i] = std::sin(t[i]) * std::exp(-0.02 * t[i]) + noise(rng) + (i % 4999 == 0 ? 0.5 : 0.0);
  }
  const Rgba ink{0, 114, 178};
  Image full(1080, 300), reduced(1080, 300);
  CoverageMask mask(1080, 300);
  mask.set_clip(g.box());
  std::vector<PointPx> all;
  for (std::size_t i = 0; i < t.size(); ++i) all.push_back({g.x_of(t[i]), g.y_of(v[i])});
  mask.polyline(all, 2.0);
  mask.composite(full, ink);
  const auto lines = decimate_columns(t, v, g);
  std::size_t points = 0;
  for (const auto& l : lines) {
    mask.polyline(l, 2.0);
    points += l.size();
  }
  mask.composite(reduced, ink);
  EXPECT_LT(points, 4u * 1001u);
  // Every pixel one drawing covers fully, the other covers at least partly ...
  const Rgba white{255, 255, 255, 255};
  long inked = 0, lost = 0;
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 1080; ++x) {
      inked += reduced.at(x, y) == ink;
      lost += (full.at(x, y) == ink && reduced.at(x, y) == white) ||
              (reduced.at(x, y) == ink && full.at(x, y) == white);
    }
  EXPECT_GT(inked, 15000);  // a real curve, not two blank images
  EXPECT_EQ(lost, 0);
  // ... the fully covered rows of each column reach as far up and down, to a pixel (spikes
  // kept; the pixel is the sub-column position of the kept extreme) ...
  int worst = 0;
  for (int x = g.x0_px; x < g.x1_px; ++x) {
    const auto extent = [&](const Image& img) {
      int top = -1, bottom = -1;
      for (int y = 0; y < 300; ++y)
        if (img.at(x, y) == ink) {
          if (top < 0) top = y;
          bottom = y;
        }
      return std::pair{top, bottom};
    };
    const auto [ft, fb] = extent(full);
    const auto [rt, rb] = extent(reduced);
    worst = std::max({worst, std::abs(ft - rt), std::abs(fb - rb)});
  }
  EXPECT_LE(worst, 1);
  // ... and what differs is anti-aliasing at the edges.
  const ImageDiff d = compare_images(full, reduced, 64);
  EXPECT_LT(d.mean_abs, 0.5);
  EXPECT_LT(d.share_over_tolerance, 0.005);
}

TEST(Figures, PngsDecodeAtTheRequestedSizeAndAreNotBlank) {
  const std::vector<RunTrace> runs{sine_trace("PID")};
  for (auto [w, h] : {std::pair{1200, 900}, std::pair{800, 600}, std::pair{1600, 700}}) {
    PlotStyle st;
    st.width_px = w;
    st.height_px = h;
    for (const Figure& f :
         {plot_attitude(runs, st), plot_rates(runs, st), plot_moments(runs, st)}) {
      const Image back = decode_png(encode_png(f.image));
      EXPECT_EQ(back.width, w);
      EXPECT_EQ(back.height, h);
      ASSERT_EQ(f.panels.size(), 3u);
      long ink = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) ink += back.at(x, y) != st.background;
      EXPECT_GT(ink, w * h / 100) << w << "x" << h;
    }
  }
}

TEST(Figures, TextIsDrawnAndNoLabelsOverlap) {
  const std::vector<RunTrace> runs{sine_trace("PID"), sine_trace("adaptive", 2000, 20, 25, 0.5)};
  for (const Figure& f : {plot_attitude(runs), plot_rates(runs), plot_moments(runs)}) {
    EXPECT_GT(count_dark(f.image, f.title_box), 100);
    const PanelGeometry& first = f.panels.front();
    EXPECT_LT(f.title_box.y1, first.y0_px);
    // Tick labels: at least three per panel to the left of the box, and under the last panel.
    for (const PanelGeometry& g : f.panels) {
      int labels = 0;
      for (const TextItem& t : f.texts)
        if (t.box.x1 <= g.x0_px && t.box.y0 >= g.y0_px - 12 && t.box.y1 <= g.y1_px + 12 &&
            t.box.y1 - t.box.y0 < t.box.x1 - t.box.x0 + 30)
          ++labels;
      EXPECT_GE(labels, 3);
    }
    int bottom_labels = 0;
    for (const TextItem& t : f.texts) bottom_labels += t.box.y0 > f.panels.back().y1_px;
    EXPECT_GE(bottom_labels, 4);  // "0" ... "20" and the axis label
    for (std::size_t i = 0; i < f.texts.size(); ++i) {
      const TextItem& t = f.texts[i];
      EXPECT_GT(count_dark(f.image, t.box), 5) << "no ink for \"" << t.text << "\"";
      EXPECT_GE(t.box.x0, 0) << t.text;
      EXPECT_LE(t.box.x1, f.image.width) << t.text;
      for (std::size_t j = i + 1; j < f.texts.size(); ++j)
        EXPECT_FALSE(t.box.overlaps(f.texts[j].box))
            << "\"" << t.text << "\" overlaps \"" << f.texts[j].text << "\"";
      for (const PanelGeometry& g : f.panels) EXPECT_FALSE(t.box.overlaps(g.box())) << t.text;
    }
  }
}

// The curve colour sits where the mapping puts the samples, and nowhere outside the panels but
// in its legend swatch.
TEST(Figures, CurveIsDrawnAtTheMappedSamplesAndOnlyInsideThePanels) {
  const RunTrace tr = sine_trace("PID", 400);
  const Figure f = plot_attitude({tr});
  ASSERT_EQ(f.panels.size(), 3u);
  const Image& img = f.image;
  int checked = 0;
  for (int a = 0; a < 3; ++a) {
    const PanelGeometry& g = f.panels[a];
    for (std::size_t i = 0; i < tr.t_s.size(); i += 7) {
      const double v = tr.euler_rad[i][a] / kDeg;
      const int x = static_cast<int>(std::floor(g.x_of(tr.t_s[i])));
      const int y = static_cast<int>(std::floor(g.y_of(v)));
      // Clear of the frame's ticks and of the dashed setpoint at 0.
      if (x < g.x0_px + 10 || x >= g.x1_px - 10 || std::abs(g.y_of(0) - y) < 6) continue;
      EXPECT_TRUE(colour_near(img, x, y, kRun0, 1)) << "panel " << a << " t " << tr.t_s[i];
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
  ASSERT_EQ(f.legend.size(), 2u);  // the run and "desired"
  long outside = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      if (!is_colour(img, x, y, kRun0)) continue;
      bool inside = f.legend[0].swatch.contains(x, y);
      for (const PanelGeometry& g : f.panels) inside = inside || g.contains(x, y);
      outside += !inside;
    }
  EXPECT_EQ(outside, 0);
  EXPECT_GT(count_colour(img, f.legend[0].swatch, kRun0), 20);
}

// A pixel of the first run's blue, fully or partly covered (blended with white, the grid or
// the dashed setpoint drawn over it): blue well above red, whatever the lightness.
bool bluish(Rgba c) { return c.b > c.r + 50 && c.b > c.g; }

std::vector<int> rows_where(const Image& img, int x, const PanelGeometry& g, bool (*pred)(Rgba)) {
  std::vector<int> rows;
  for (int y = g.y0_px; y < g.y1_px; ++y)
    if (pred(img.at(x, y))) rows.push_back(y);
  return rows;
}

int nearest_row(const std::vector<int>& rows, int y) {
  int best = 1 << 20;
  for (int r : rows) best = std::min(best, std::abs(r - y));
  return best;
}

// Fig. 5 of a real run: where the samples say pitch first crosses its setpoint after the step
// at t = 5 s, the drawn curve meets the drawn setpoint line.
TEST(PaperRun, PitchMeetsItsSetpointWhereTheSamplesCross) {
  const RunTrace tr = paper_trace(engine::ControllerKind::kPid, "PID");
  const Figure f = plot_attitude({tr});
  const PanelGeometry& g = f.panels[1];
  std::size_t i = 0;
  while (i < tr.t_s.size() && tr.t_s[i] < 5.0) ++i;
  const std::size_t step = i;
  const double theta_d = tr.euler_d_rad[step].y();
  ASSERT_NEAR(theta_d / kDeg, -20.0, 1e-9);  // Table 4, 5-10 s
  std::optional<std::size_t> cross;
  for (++i; i < tr.t_s.size() && tr.t_s[i] < 10.0 && !cross; ++i)
    if ((tr.euler_rad[i - 1].y() - theta_d) * (tr.euler_rad[i].y() - theta_d) <= 0) cross = i;
  ASSERT_TRUE(cross) << "pitch never reached its setpoint in the first segment";
  const double tc = tr.t_s[*cross];
  const int x = static_cast<int>(std::floor(g.x_of(tc)));
  const int y_sp = static_cast<int>(std::floor(g.y_of(theta_d / kDeg)));
  // The curve comes within 2 px of the setpoint's row at that column (or a neighbour) ...
  int gap = 1 << 20;
  for (int dx = -1; dx <= 1; ++dx)
    gap = std::min(gap, nearest_row(rows_where(f.image, x + dx, g, bluish), y_sp));
  EXPECT_LE(gap, 2) << "t " << tc << " column " << x << " row " << y_sp;
  // ... the setpoint line is really at that row: dashes along it after the crossing ...
  int dashes = 0;
  for (int c = x + 2; c < x + 42; ++c)
    dashes += dark(f.image.at(c, y_sp)) || dark(f.image.at(c, y_sp + 1));
  EXPECT_GT(dashes, 15);
  // ... and during the steep part of the step the curve is where its samples are, far from the
  // setpoint (so the meeting above is not a curve drawn flat on the line everywhere).
  for (double t : {5.1, 5.2, 5.3, 5.45}) {
    std::size_t k = step;
    while (tr.t_s[k] < t) ++k;
    const int xc = static_cast<int>(std::floor(g.x_of(tr.t_s[k])));
    const int yc = static_cast<int>(std::floor(g.y_of(tr.euler_rad[k].y() / kDeg)));
    const std::vector<int> rows = rows_where(f.image, xc, g, bluish);
    EXPECT_LE(nearest_row(rows, yc), 1) << "t " << t;
    EXPECT_GT(std::abs(yc - y_sp), 6) << "t " << t;
  }
  save(f, "paper_pid_attitude.png");
}

TEST(PaperRun, OverlaidPidAndAdaptiveExamples) {
  const std::vector<RunTrace> runs{paper_trace(engine::ControllerKind::kPid, "PID"),
                                   paper_trace(engine::ControllerKind::kAdaptive, "adaptive")};
  const Figure att = plot_attitude(runs), rates = plot_rates(runs), mom = plot_moments(runs);
  for (const Figure* f : {&att, &rates, &mom}) {
    ASSERT_GE(f->legend.size(), 2u);
    EXPECT_EQ(f->legend[0].label, "PID");
    EXPECT_EQ(f->legend[1].label, "adaptive");
    // Both curves show in every panel, though they overlap where the controllers agree.
    for (const PanelGeometry& g : f->panels) {
      EXPECT_GT(count_colour(f->image, g.box(), kRun0), 200);
      EXPECT_GT(count_colour(f->image, g.box(), kRun1), 50);
    }
  }
  save(att, "paper_attitude.png");
  save(rates, "paper_rates.png");
  save(mom, "paper_moments.png");
  PlotStyle small;
  small.width_px = 800;
  small.height_px = 600;
  save(plot_attitude(runs, small), "paper_attitude_800x600.png");
  PlotStyle deg;
  deg.rates_deg_per_s = true;
  save(plot_rates(runs, deg), "paper_rates_deg.png");
}

TEST(Figures, TwoRunsShowBothColoursAndLegendSwatches) {
  const std::vector<RunTrace> runs{sine_trace("PID"), sine_trace("adaptive", 1500, 20, 20, 1.0)};
  const Figure f = plot_rates(runs);
  ASSERT_EQ(f.legend.size(), 2u);
  EXPECT_EQ(f.legend[0].label, "PID");
  EXPECT_EQ(f.legend[1].label, "adaptive");
  EXPECT_GT(count_colour(f.image, f.legend[0].swatch, kRun0), 20);
  EXPECT_EQ(count_colour(f.image, f.legend[0].swatch, kRun1), 0);
  EXPECT_GT(count_colour(f.image, f.legend[1].swatch, kRun1), 20);
  EXPECT_EQ(count_colour(f.image, f.legend[1].swatch, kRun0), 0);
  EXPECT_FALSE(f.legend[0].text.overlaps(f.legend[1].swatch));
  EXPECT_GT(count_dark(f.image, f.legend[0].text), 10);
  EXPECT_GT(count_dark(f.image, f.legend[1].text), 10);
  for (const PanelGeometry& g : f.panels) {
    EXPECT_GT(count_colour(f.image, g.box(), kRun0), 500);
    EXPECT_GT(count_colour(f.image, g.box(), kRun1), 500);
  }
}

TEST(Figures, MomentLimitsAreDrawnAtYOfPlusMinusLimit) {
  const Figure f = plot_moments({sine_trace("PID")});
  const Rgba lim = kStyle.limit_colour;
  for (const PanelGeometry& g : f.panels) {
    for (double v : {50.0, -50.0}) {
      const int r = static_cast<int>(std::floor(g.y_of(v)));
      int cols = 0;
      for (int x = g.x0_px; x < g.x1_px; ++x) cols += colour_near(f.image, x, r, lim, 1, 40);
      // Dashes of 14 on, 6 off: about 70 % of the columns, less what the curve covers.
      EXPECT_GT(cols, 0.45 * (g.x1_px - g.x0_px)) << v;
      // The label sits level with the line in the right margin.
      bool labelled = false;
      for (const TextItem& t : f.texts)
        labelled = labelled || (t.box.x0 > g.x1_px && t.box.y0 < r && t.box.y1 > r &&
                                t.text == (v > 0 ? "+50 N m" : "\u221250 N m"));
      EXPECT_TRUE(labelled) << v;
    }
    // Nothing of the limit colour half-way between the lines and the zero row.
    const int mid = static_cast<int>(std::floor(g.y_of(25.0)));
    int cols = 0;
    for (int x = g.x0_px + 10; x < g.x1_px - 10; ++x) cols += is_colour(f.image, x, mid, lim, 10);
    EXPECT_LT(cols, 5);
  }
}

// The x-y chart of the tuning section: a log axis spaces decades evenly, marks sit where the
// mapping says, points the axis cannot show are left out, and no two labels overlap.
TEST(Chart, LogAxisSpacesDecadesEvenlyAndSkipsWhatItCannotShow) {
  ChartSpec spec;
  spec.title = "log";
  spec.x_label = "evaluation";
  spec.y_label = "objective (s)";
  spec.log_y = true;
  const Rgba blue{0, 114, 178}, green{0, 158, 115};
  ChartSeries points;
  points.label = "points";
  points.x = {1, 2, 3, 4, 5};
  points.y = {0.1, 1, 10, -1, NAN};
  points.colour = blue;
  points.marker = Marker::kDisc;
  points.marker_px = 6.0;
  spec.series.push_back(points);
  ChartSeries line;
  line.label = "best";
  line.x = {1, 5};
  line.y = {0.1, 0.1};
  line.colour = green;
  line.line = line.steps = true;
  spec.series.push_back(line);
  const Chart c = plot_chart(spec);
  ASSERT_EQ(c.points.size(), 2u);
  ASSERT_EQ(c.points[0].size(), 3u) << "-1 and NaN have no place on a log axis";
  EXPECT_NEAR(c.points[0][1].y - c.points[0][0].y, c.points[0][2].y - c.points[0][1].y, 1e-9);
  EXPECT_LT(c.points[0][2].y, c.points[0][0].y) << "larger values higher up";
  for (const auto& p : c.points[0]) {
    EXPECT_TRUE(is_colour(c.figure.image, int(p.x), int(p.y), blue) ||
                is_colour(c.figure.image, int(p.x), int(p.y), green))
        << p.x << ", " << p.y;
  }
  const PointPx ten = c.pixel_of(3, 10);
  EXPECT_NEAR(ten.x, c.points[0][2].x, 1e-9);
  EXPECT_NEAR(ten.y, c.points[0][2].y, 1e-9);
  EXPECT_TRUE(colour_near(c.figure.image, int(c.pixel_of(3, 0.1).x), int(c.pixel_of(3, 0.1).y), green, 1))
      << "the line runs along 0.1";
  for (const char* label : {"0.1", "1", "10"}) {
    bool found = false;
    for (const auto& t : c.figure.texts) found = found || t.text == label;
    EXPECT_TRUE(found) << "decade " << label << " is labelled";
  }
  for (size_t i = 0; i < c.figure.texts.size(); ++i)
    for (size_t j = i + 1; j < c.figure.texts.size(); ++j)
      EXPECT_FALSE(c.figure.texts[i].box.overlaps(c.figure.texts[j].box))
          << c.figure.texts[i].text << " / " << c.figure.texts[j].text;
  spec.series[0].y.pop_back();
  EXPECT_THROW(plot_chart(spec), std::invalid_argument);
}

TEST(Chart, DecadeLabelsAreShortAndSigned) {
  EXPECT_EQ(format_decade(0.01), "0.01");
  EXPECT_EQ(format_decade(1000), "1000");
  EXPECT_EQ(format_decade(1e4), "1e4");
  EXPECT_EQ(format_decade(2e5), "2e5");
  EXPECT_EQ(format_decade(1e-3), "1e\u22123");
}

TEST(BadInput, EmptyListNamesIt) {
  try {
    plot_attitude({});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("runs is empty"), std::string::npos) << e.what();
  }
  EXPECT_THROW(plot_rates({}), std::invalid_argument);
  EXPECT_THROW(plot_moments({}), std::invalid_argument);
}

TEST(BadInput, MismatchedLengthsNameTheField) {
  const auto expect_names = [](RunTrace tr, const std::string& field) {
    try {
      plot_moments({tr});
      FAIL() << "no throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("\"PID\""), std::string::npos) << e.what();
    }
  };
  RunTrace a = sine_trace("PID", 50);
  a.tau_B_Nm.pop_back();
  expect_names(a, "tau_B_Nm");
  RunTrace b = sine_trace("PID", 50);
  b.euler_d_rad.push_back(Eigen::Vector3d::Zero());
  expect_names(b, "euler_d_rad");
  RunTrace c = sine_trace("PID", 50);
  c.t_s.clear();
  expect_names(c, "t_s");
  RunTrace d = sine_trace("PID", 50);
  std::swap(d.t_s[10], d.t_s[11]);
  expect_names(d, "t_s");
  RunTrace e = sine_trace("PID", 50);
  e.torque_limit_Nm = 0.0;
  expect_names(e, "torque_limit_Nm");
}

TEST(BadInput, NonFiniteSamplesLeaveAGapAndStillRender) {
  RunTrace tr = sine_trace("PID", 2000);
  // Pitch NaN over t in [7, 9) s, one infinite yaw sample, one NaN time.
  for (std::size_t i = 0; i < tr.t_s.size(); ++i)
    if (tr.t_s[i] >= 7.0 && tr.t_s[i] < 9.0) tr.euler_rad[i].y() = NAN;
  tr.euler_rad[300].z() = INFINITY;
  tr.t_s[1500] = NAN;
  EXPECT_NO_THROW(plot_rates({tr}));
  EXPECT_NO_THROW(plot_moments({tr}));
  const Figure f = plot_attitude({tr});
  const PanelGeometry& g = f.panels[1];
  const auto column_has_curve = [&](double t) {
    const int x = static_cast<int>(std::floor(g.x_of(t)));
    for (int y = g.y0_px; y < g.y1_px; ++y)
      if (is_colour(f.image, x, y, kRun0)) return true;
    return false;
  };
  EXPECT_TRUE(column_has_curve(6.5));
  EXPECT_FALSE(column_has_curve(8.0));
  EXPECT_TRUE(column_has_curve(9.5));
  // The range ignores the infinity: yaw's panel still spans about +-10 deg.
  EXPECT_LT(f.panels[2].v_max, 15.0);
  EXPECT_GT(f.panels[2].v_min, -15.0);
  // All samples non-finite: an empty panel, no crash.
  RunTrace nan = sine_trace("PID", 20);
  for (auto& v : nan.euler_rad) v.setConstant(NAN);
  EXPECT_NO_THROW(plot_attitude({nan}));
}

TEST(BadInput, MissingFontIsNamedInTheError) {
  PlotStyle st;
  st.font_path = "/nonexistent/fonts/NoSuchFont.ttf";
  try {
    plot_attitude({sine_trace("PID", 50)}, st);
    FAIL() << "no throw";
  } catch (const FontError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/fonts/NoSuchFont.ttf"), std::string::npos)
        << e.what();
  }
  // A file that exists but is no font.
  st.font_path = std::string(AUVTUNE_SOURCE_DIR) + "/config/physics.json";
  EXPECT_THROW(plot_rates({sine_trace("PID", 50)}, st), FontError);
}

TEST(BadInput, BadStyleSizesAreRejected) {
  PlotStyle st;
  st.width_px = 0;
  EXPECT_THROW(plot_attitude({sine_trace("PID", 50)}, st), std::invalid_argument);
  st.width_px = 1200;
  st.height_px = 60;  // no room for three panels
  EXPECT_THROW(plot_attitude({sine_trace("PID", 50)}, st), std::invalid_argument);
}

}  // namespace
}  // namespace auvtune::render
