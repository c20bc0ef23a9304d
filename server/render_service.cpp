#include "render_service.hpp"

#include <cstdio>

#include "io/config_json.hpp"

namespace auvtune::server {

RenderService::RenderService() : thread_([this] { main(); }) {}

RenderService::~RenderService() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

bool RenderService::post(std::function<void(Context&)> job) {
  {
    std::lock_guard lk(mu_);
    if (stopping_ || queue_.size() >= kMaxQueued) return false;
    queue_.push_back(std::move(job));
  }
  cv_.notify_one();
  return true;
}

void RenderService::main() {
  Context ctx;  // lives on this thread, as its OSMesa contexts must
  for (;;) {
    std::function<void(Context&)> job;
    {
      std::unique_lock lk(mu_);
      cv_.wait(lk, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    try {
      job(ctx);
    } catch (const std::exception& e) {
      // Jobs answer their own errors; this only keeps a bug from ending the thread.
      std::fprintf(stderr, "render: %s\n", e.what());
    }
  }
}

render::SceneRenderer& RenderService::Context::renderer(const render::SceneSetup& setup,
                                                         int width_px, int height_px) {
  engine::Config keyed;
  keyed.tank = setup.tank;
  keyed.vehicle = setup.vehicle;
  const engine::io::Json j = engine::io::to_json(keyed);
  const std::string key = std::to_string(width_px) + "x" + std::to_string(height_px) + " " +
                          j["tank"].dump() + j["vehicle"].dump() + setup.mesh_path.string();
  auto& slot = cache_[key];
  if (!slot) {
    // A handful of sizes at most in practice; past that, start over rather than grow.
    if (cache_.size() > 4) {
      cache_.clear();
      return renderer(setup, width_px, height_px);
    }
    slot = std::make_unique<render::SceneRenderer>(setup, width_px, height_px);
  }
  return *slot;
}

}  // namespace auvtune::server
