// The row store of a session: every sample ever taken, as rows of doubles,
// and the budget that bounds the rows of every session of a server together.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace gran {

/// The bytes held by the row stores that share it (granserve's
/// --max-series-mib). Thread-safe; a store adds what it allocates and
/// subtracts what it frees, so exceeded() is the server's state at once.
class SeriesBudget {
 public:
  explicit SeriesBudget(std::uint64_t max_bytes) : max_(max_bytes) {}
  void add(std::int64_t bytes) { used_.fetch_add(bytes, std::memory_order_relaxed); }
  std::int64_t used() const { return used_.load(std::memory_order_relaxed); }
  std::uint64_t max() const { return max_; }
  bool exceeded() const { return used() >= static_cast<std::int64_t>(max_); }

 private:
  const std::uint64_t max_;
  std::atomic<std::int64_t> used_{0};
};

/// Every sample ever taken, in blocks so that appending never moves old rows.
class RowStore {
 public:
  explicit RowStore(int width = 1) : width_(width) {}
  ~RowStore() { clear(width_); }
  RowStore(const RowStore&) = delete;
  RowStore& operator=(const RowStore&) = delete;
  int width() const { return width_; }
  std::uint64_t size() const { return size_; }
  /// Counts this store's blocks in `budget` (null: none) from now on.
  void set_budget(std::shared_ptr<SeriesBudget> budget);
  void clear(int width);
  /// Appends whole rows (`values.size()` a multiple of width()).
  void append(const std::vector<double>& values);
  /// Copies rows [first, last) to `out` (appended).
  void copy(std::uint64_t first, std::uint64_t last, std::vector<double>& out) const;

 private:
  static constexpr std::uint64_t kBlockRows = 4096;
  std::int64_t block_bytes() const {
    return static_cast<std::int64_t>(kBlockRows * static_cast<std::uint64_t>(width_) * sizeof(double));
  }
  int width_;
  std::uint64_t size_ = 0;
  std::vector<std::vector<double>> blocks_;
  std::shared_ptr<SeriesBudget> budget_;  // shared: a session may outlive its manager
};

}  // namespace gran
