// The row store of a session: every sample ever taken, as rows of doubles.
#pragma once

#include <cstdint>
#include <vector>

namespace gran {

/// Every sample ever taken, in blocks so that appending never moves old rows.
class RowStore {
 public:
  explicit RowStore(int width = 1) : width_(width) {}
  int width() const { return width_; }
  std::uint64_t size() const { return size_; }
  void clear(int width);
  /// Appends whole rows (`values.size()` a multiple of width()).
  void append(const std::vector<double>& values);
  /// Copies rows [first, last) to `out` (appended).
  void copy(std::uint64_t first, std::uint64_t last, std::vector<double>& out) const;

 private:
  static constexpr std::uint64_t kBlockRows = 4096;
  int width_;
  std::uint64_t size_ = 0;
  std::vector<std::vector<double>> blocks_;
};

}  // namespace gran
