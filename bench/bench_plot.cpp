// Figure making for the paper report (issue 5): the whole report (two runs, three figures, a
// few scene snapshots) should take under 3 s, so each figure should stay near 100 ms or less.
// The figures of record are BM_PlotAttitude/Rates/Moments on two 50 s runs at 1 kHz (50,000
// samples per curve, PID and adaptive overlaid), and BM_EncodePng at zlib level 1.
#include <benchmark/benchmark.h>

#include "io/config_json.hpp"
#include "plot/plot.hpp"
#include "runner.hpp"

namespace {
using namespace auvtune;

render::RunTrace paper_trace(engine::ControllerKind kind, const char* label) {
  engine::Config cfg =
      io::load_config({std::string(AUVTUNE_SOURCE_DIR) + "/config", "paper-table4", {}});
  cfg.controller = kind;
  std::vector<engine::ControlSample> samples;
  engine::run_config(cfg, [&](const engine::ControlSample& s) { samples.push_back(s); });
  return render::trace_from_samples(label, samples, cfg.controllers.torque_limit_Nm);
}

const std::vector<render::RunTrace>& paper_runs() {
  static const std::vector<render::RunTrace> runs{
      paper_trace(engine::ControllerKind::kPid, "PID"),
      paper_trace(engine::ControllerKind::kAdaptive, "adaptive")};
  return runs;
}

template <render::Figure (*Plot)(const std::vector<render::RunTrace>&, const render::PlotStyle&)>
void BM_Plot(benchmark::State& state) {
  const auto& runs = paper_runs();
  for (auto _ : state) {
    render::Figure f = Plot(runs, {});
    benchmark::DoNotOptimize(f.image.rgba.data());
  }
  state.counters["samples_per_curve"] = static_cast<double>(runs[0].t_s.size());
}
void BM_PlotAttitude(benchmark::State& s) { BM_Plot<render::plot_attitude>(s); }
void BM_PlotRates(benchmark::State& s) { BM_Plot<render::plot_rates>(s); }
void BM_PlotMoments(benchmark::State& s) { BM_Plot<render::plot_moments>(s); }

void BM_EncodePng(benchmark::State& state) {
  const render::Figure f = render::plot_attitude(paper_runs(), {});
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto png = render::encode_png(f.image, 1);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_kB"] = bytes / 1024.0;
}

// The plot part of the paper report end to end: both runs simulated, three figures drawn and
// encoded (the scene snapshots are measured by the scene's own benchmark).
void BM_PaperReportPlots(benchmark::State& state) {
  for (auto _ : state) {
    const std::vector<render::RunTrace> runs{
        paper_trace(engine::ControllerKind::kPid, "PID"),
        paper_trace(engine::ControllerKind::kAdaptive, "adaptive")};
    for (auto* plot : {&render::plot_attitude, &render::plot_rates, &render::plot_moments}) {
      const auto png = render::encode_png(plot(runs, {}).image, 1);
      benchmark::DoNotOptimize(png.data());
    }
  }
}

}  // namespace

BENCHMARK(BM_PlotAttitude)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlotRates)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlotMoments)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperReportPlots)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
