// Pictures for the server (issue 5, "Server"): one thread that owns the OSMesa contexts (one
// context per rendering thread) and runs render jobs in order, so neither the simulation thread
// nor the I/O thread ever waits for llvmpipe or zlib. The queue is short and bounded: a client
// that asks for more pictures than the thread can make gets "busy" at once instead of a growing
// backlog.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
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
  class Context {
   public:
    render::SceneRenderer& renderer(const render::SceneSetup& setup, int width_px, int height_px);

   private:
    std::map<std::string, std::unique_ptr<render::SceneRenderer>> cache_;
  };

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
