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
  const io::Json j = io::to_json(keyed);
  const std::string key = std::to_string(width_px) + "x" + std::to_string(height_px) + " " +
                          j["tank"].dump() + j["vehicle"].dump() + setup.mesh_path.string();
  for (auto it = cache_.begin(); it != cache_.end(); ++it) {
    if (it->key == key) {
      cache_.splice(cache_.begin(), cache_, it);  // now the most recent
      return *cache_.front().renderer;
    }
  }
  const size_t bytes = static_cast<size_t>(width_px) * static_cast<size_t>(height_px) * kBytesPerPixel;
  while (!cache_.empty() && cached_bytes() + bytes > budget_bytes_) cache_.pop_back();
  cache_.push_front({key, bytes, std::make_unique<render::SceneRenderer>(setup, width_px, height_px)});
  return *cache_.front().renderer;
}

size_t RenderService::Context::cached_bytes() const {
  size_t total = 0;
  for (const auto& e : cache_) total += e.bytes;
  return total;
}

}  // namespace auvtune::server
