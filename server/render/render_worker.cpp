#include "server/render/render_worker.h"

#include "server/render/renderer.h"

namespace gran {

RenderWorker::RenderWorker(std::size_t max_queued)
    : max_queued_(max_queued), thread_([this] { main(); }) {}

RenderWorker::~RenderWorker() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

std::optional<std::future<std::string>> RenderWorker::submit(Snapshot snapshot, int width,
                                                             int height, std::string caption,
                                                             double view_top) {
  std::lock_guard lock(mu_);
  if (stopping_ || jobs_.size() >= max_queued_) return std::nullopt;
  jobs_.push_back({std::move(snapshot), width, height, std::move(caption), view_top, {}});
  std::future<std::string> png = jobs_.back().png.get_future();
  cv_.notify_one();
  return png;
}

void RenderWorker::main() {
  std::unique_lock lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
    if (stopping_) break;  // pending promises break: their waiters get an error
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    try {
      job.png.set_value(
          render_snapshot_png(job.snapshot, job.width, job.height, job.caption, job.view_top));
    } catch (...) {
      job.png.set_exception(std::current_exception());
    }
    lock.lock();
  }
}

}  // namespace gran
