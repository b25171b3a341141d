// The row store of a session: every sample ever taken, as rows of doubles,
// and the budget that bounds the rows of every session of a server together.
//
// Long series spill to disk: with spill enabled, only the newest
// kResidentBlocks blocks of 4096 rows stay in memory (about 33 MB for two
// species); older full blocks are written to an anonymous file (in the data
// dir, else the temporary dir: unlinked at once, so it goes when the store
// does) and read back when copied. A block that cannot be written (a full
// disk) stays in memory: nothing is lost, the budget counts it.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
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
  ~RowStore();
  RowStore(const RowStore&) = delete;
  RowStore& operator=(const RowStore&) = delete;
  int width() const { return width_; }
  std::uint64_t size() const { return size_; }
  /// Counts this store's blocks in memory in `budget` (null: none) from now on.
  void set_budget(std::shared_ptr<SeriesBudget> budget);
  /// Spills old blocks to an anonymous file in `dir` ("" : the temporary
  /// dir). Returns "" or why spilling is off (the rows then stay in memory).
  std::string enable_spill(const std::string& dir);
  /// Blocks written to the spill file, and held in memory.
  std::uint64_t spilled_blocks() const { return spilled_; }
  std::uint64_t resident_blocks() const { return blocks_.size() - spilled_; }
  void clear(int width);  ///< also empties the spill file
  /// Appends whole rows (`values.size()` a multiple of width()).
  void append(const std::vector<double>& values);
  /// Copies rows [first, last) to `out` (appended). Throws
  /// std::runtime_error when the spill file cannot be read back.
  void copy(std::uint64_t first, std::uint64_t last, std::vector<double>& out) const;

  static constexpr std::uint64_t kBlockRows = 4096;
  static constexpr std::uint64_t kResidentBlocks = 64;

 private:
  /// Writes the oldest resident full blocks beyond kResidentBlocks out.
  void spill_old_blocks();
  std::int64_t block_bytes() const {
    return static_cast<std::int64_t>(kBlockRows * static_cast<std::uint64_t>(width_) * sizeof(double));
  }
  int width_;
  std::uint64_t size_ = 0;
  std::vector<std::vector<double>> blocks_;  // a spilled block is empty here
  std::uint64_t spilled_ = 0;                // blocks [0, spilled_) are in the file
  int spill_fd_ = -1;
  bool spill_stopped_ = false;  // a write failed: later blocks stay in memory
  std::shared_ptr<SeriesBudget> budget_;  // shared: a session may outlive its manager
};

}  // namespace gran
