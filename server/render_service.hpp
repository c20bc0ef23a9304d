// Pictures for the server (issue 5, "Server"): one thread that owns the OSMesa contexts (one
// context per rendering thread) and runs render jobs in order, so neither the simulation thread
// nor the I/O thread ever waits for llvmpipe or zlib. The queue is short and bounded: a client
// that asks for more pictures than the thread can make gets "busy" at once instead of a growing
// backlog.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "scene/scene_renderer.hpp"

namespace auvtune::server {

class RenderService {
 public:
  static constexpr size_t kMaxQueued = 8;

  RenderService();
  ~RenderService();  // runs what is queued, then joins
  RenderService(const RenderService&) = delete;
  RenderService& operator=(const RenderService&) = delete;

  // What a job may use on the render thread: a renderer for a setup and size, kept for the next
  // job with the same ones (making a context and its shaders costs more than a frame).
  // The renderers kept are bounded by their buffers' bytes, least recently used out first; the
  // one asked for is always made, even alone over the budget.
  class Context {
   public:
    explicit Context(size_t budget_bytes = kCacheBudgetBytes) : budget_bytes_(budget_bytes) {}
    render::SceneRenderer& renderer(const render::SceneSetup& setup, int width_px, int height_px);
    size_t cached_bytes() const;
    size_t cached_count() const { return cache_.size(); }

    // llvmpipe's colour, depth and multisample buffers and the read-back image: 4096 x 4096
    // measured about 225 MB a renderer, 13.4 bytes a pixel.
    static constexpr size_t kBytesPerPixel = 16;

   private:
    struct Entry {
      std::string key;
      size_t bytes;
      std::unique_ptr<render::SceneRenderer> renderer;
    };
    size_t budget_bytes_;
    std::list<Entry> cache_;  // most recently used first
  };
  // Two 1280 x 720 renderers fit many times over; one 4096 x 4096 fits alone.
  static constexpr size_t kCacheBudgetBytes = 320u << 20;

  // False (and the job dropped) when kMaxQueued jobs are already waiting.
  bool post(std::function<void(Context&)> job);

 private:
  void main();
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void(Context&)>> queue_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace auvtune::server
