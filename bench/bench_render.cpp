// Scene pictures on llvmpipe. The figure of record is BM_Snapshot1280x720: one iso frame at
// 1280x720 rendered and encoded as PNG at zlib level 1, what a live snapshot costs (target
// under 60 ms). The render and the encoding are also timed alone, and the render with 4x MSAA,
// the report-figure setting. Wall-clock time: llvmpipe rasterises on its own threads.
#include <benchmark/benchmark.h>

#include <cmath>

#include "scene_renderer.hpp"
#include "so3.hpp"

namespace {
using namespace auvtune;
using namespace auvtune::render;

// A frame with everything in it: attitude error (ghost), a 500-point trail, two contacts.
SceneFrame busy_frame() {
  SceneFrame f;
  f.p_N_m = Eigen::Vector3d(1.5, -1.0, 2.0);
  f.q_NB = engine::quat_from_euler_zyx(0.2, -0.14, -0.44);
  f.q_NB_desired = engine::quat_from_euler_zyx(0.0, 0.0, 0.17);
  for (int i = 0; i <= 500; ++i) {
    const double s = 1.0 - i / 500.0;
    f.trail_N_m.push_back(f.p_N_m +
                          Eigen::Vector3d(-2.5 * s, 0.8 * std::sin(2.5 * s), 0.4 * s * s));
  }
  f.contacts_N_m.push_back(f.p_N_m + f.q_NB * Eigen::Vector3d(0.2625, 0.203, 0.1975));
  f.contacts_N_m.push_back(f.p_N_m + f.q_NB * Eigen::Vector3d(0.2625, 0.203, -0.1975));
  return f;
}

SceneRenderer make_renderer(int w, int h, int msaa) {
  SceneSetup setup;
  setup.msaa_samples = msaa;
  SceneRenderer r(setup, w, h);
  r.render(busy_frame(), CameraPreset::kIso);  // the first picture compiles the shaders
  return r;
}

void BM_Snapshot1280x720(benchmark::State& state) {
  SceneRenderer r = make_renderer(1280, 720, 0);
  const SceneFrame f = busy_frame();
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto png = encode_png(r.render(f, CameraPreset::kIso), 1);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_kB"] = double(bytes) / 1000.0;
}

void BM_Render(benchmark::State& state) {
  SceneRenderer r = make_renderer(int(state.range(0)), int(state.range(1)), int(state.range(2)));
  const SceneFrame f = busy_frame();
  for (auto _ : state) {
    const Image img = r.render(f, CameraPreset::kIso);
    benchmark::DoNotOptimize(img.rgba.data());
  }
}

void BM_EncodePng1280x720(benchmark::State& state) {
  const Image img = make_renderer(1280, 720, 0).render(busy_frame(), CameraPreset::kIso);
  for (auto _ : state) {
    const auto png = encode_png(img, 1);
    benchmark::DoNotOptimize(png.data());
  }
}

}  // namespace

BENCHMARK(BM_Snapshot1280x720)->Unit(benchmark::kMillisecond)->UseRealTime();
// Arguments: width, height, MSAA samples.
BENCHMARK(BM_Render)
    ->Args({1280, 720, 0})
    ->Args({1280, 720, 4})
    ->Args({320, 240, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_EncodePng1280x720)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
