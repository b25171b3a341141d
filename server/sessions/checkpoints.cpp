#include "server/sessions/checkpoints.h"

#include <stdexcept>

namespace gran {

namespace {

std::size_t total_bytes(const std::vector<std::shared_ptr<const Checkpoint>>& list) {
  std::size_t n = 0;
  for (const auto& c : list) n += c->bytes();
  return n;
}

/// One thinning step: every other checkpoint of the oldest half goes (the
/// earliest stays); with fewer than three, the oldest goes.
void thin_once(std::vector<std::shared_ptr<const Checkpoint>>& list) {
  if (list.size() < 3) {
    list.erase(list.begin());
    return;
  }
  const std::size_t half = (list.size() + 1) / 2;
  std::vector<std::shared_ptr<const Checkpoint>> kept;
  kept.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (i < half && i % 2 == 1) continue;
    kept.push_back(std::move(list[i]));
  }
  list = std::move(kept);
}

}  // namespace

std::size_t Checkpoint::bytes() const { return sizeof(Checkpoint) + saved.size() + spec.config.dump().size(); }

CheckpointStore::CheckpointStore(std::size_t max_bytes, std::size_t max_count)
    : max_bytes_(max_bytes), max_count_(max_count) {}

void CheckpointStore::add(std::shared_ptr<const Checkpoint> checkpoint) {
  if (!list_.empty() && checkpoint->cycle < list_.back()->cycle) {
    throw std::logic_error("checkpoints must come in the order of their cycles");
  }
  const std::size_t size = checkpoint->bytes();
  if (size > max_bytes_) {
    too_large_ = size;
    return;
  }
  bytes_ += size;
  list_.push_back(std::move(checkpoint));
  thin();
}

void CheckpointStore::clear() {
  list_.clear();
  bytes_ = 0;
  too_large_ = 0;
}

void CheckpointStore::thin() {
  while (!list_.empty() && (bytes_ > max_bytes_ || list_.size() > max_count_)) {
    thin_once(list_);
    bytes_ = total_bytes(list_);
  }
}

std::vector<std::shared_ptr<const Checkpoint>> thinned(
    std::vector<std::shared_ptr<const Checkpoint>> list, std::size_t max_bytes,
    std::size_t max_count) {
  while (!list.empty() && (total_bytes(list) > max_bytes || list.size() > max_count)) {
    thin_once(list);
  }
  return list;
}

}  // namespace gran
