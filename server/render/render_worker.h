// One thread that renders snapshot PNGs (server/render/renderer.h), so that HTTP
// threads never run OSMesa: they hand over a copy of the state and wait for
// the bytes. The queue is bounded: when it is full, submit() refuses.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <future>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "core/edmd/snapshot.h"

namespace gran {

class RenderWorker {
 public:
  explicit RenderWorker(std::size_t max_queued = 16);
  ~RenderWorker();
  RenderWorker(const RenderWorker&) = delete;
  RenderWorker& operator=(const RenderWorker&) = delete;

  /// The PNG bytes (render_snapshot_png(), `view_top` as there), later;
  /// std::nullopt when max_queued jobs already wait.
  std::optional<std::future<std::string>> submit(Snapshot snapshot, int width, int height,
                                                 std::string caption = "", double view_top = 0.0);

 private:
  struct Job {
    Snapshot snapshot;
    int width = 0, height = 0;
    std::string caption;
    double view_top = 0.0;
    std::promise<std::string> png;
  };
  void main();

  const std::size_t max_queued_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace gran
