#include "server/sessions/row_store.h"

#include <algorithm>
#include <stdexcept>

namespace gran {

void RowStore::set_budget(std::shared_ptr<SeriesBudget> budget) {
  const auto held = static_cast<std::int64_t>(blocks_.size()) * block_bytes();
  if (budget_) budget_->add(-held);
  budget_ = std::move(budget);
  if (budget_) budget_->add(held);
}

void RowStore::clear(int width) {
  if (budget_) budget_->add(-static_cast<std::int64_t>(blocks_.size()) * block_bytes());
  width_ = std::max(width, 1);
  size_ = 0;
  blocks_.clear();
}

void RowStore::append(const std::vector<double>& values) {
  const std::size_t w = static_cast<std::size_t>(width_);
  const std::size_t rows = values.size() / w;
  for (std::size_t r = 0; r < rows; ++r) {
    if (size_ % kBlockRows == 0) {
      blocks_.emplace_back();
      blocks_.back().reserve(kBlockRows * w);
      if (budget_) budget_->add(block_bytes());
    }
    blocks_.back().insert(blocks_.back().end(), values.begin() + r * w,
                          values.begin() + (r + 1) * w);
    ++size_;
  }
}

void RowStore::copy(std::uint64_t first, std::uint64_t last, std::vector<double>& out) const {
  last = std::min(last, size_);
  const std::size_t w = static_cast<std::size_t>(width_);
  while (first < last) {
    const std::vector<double>& block = blocks_[first / kBlockRows];
    const std::uint64_t in_block = first % kBlockRows;
    const std::uint64_t n = std::min(last - first, kBlockRows - in_block);
    out.insert(out.end(), block.begin() + in_block * w, block.begin() + (in_block + n) * w);
    first += n;
  }
}

}  // namespace gran
