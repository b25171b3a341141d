#include "server/sessions/row_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace gran {

RowStore::~RowStore() {
  clear(width_);
  if (spill_fd_ >= 0) ::close(spill_fd_);
}

void RowStore::set_budget(std::shared_ptr<SeriesBudget> budget) {
  const auto held = static_cast<std::int64_t>(resident_blocks()) * block_bytes();
  if (budget_) budget_->add(-held);
  budget_ = std::move(budget);
  if (budget_) budget_->add(held);
}

std::string RowStore::enable_spill(const std::string& dir) {
  if (spill_fd_ >= 0) return "";
  std::string where = dir;
  if (where.empty()) {
    const char* tmp = std::getenv("TMPDIR");
    where = tmp != nullptr && *tmp != '\0' ? tmp : "/tmp";
  }
  // O_TMPFILE: a file without a name, gone with its descriptor.
  const int fd = ::open(where.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd < 0) return "cannot open a spill file in " + where + ": " + std::strerror(errno);
  spill_fd_ = fd;
  spill_old_blocks();
  return "";
}

void RowStore::clear(int width) {
  if (budget_) budget_->add(-static_cast<std::int64_t>(resident_blocks()) * block_bytes());
  width_ = std::max(width, 1);
  size_ = 0;
  blocks_.clear();
  spilled_ = 0;
  spill_stopped_ = false;
  if (spill_fd_ >= 0 && ::ftruncate(spill_fd_, 0) != 0) {
    // Harmless: the next blocks overwrite the file from offset 0.
  }
}

void RowStore::spill_old_blocks() {
  if (spill_fd_ < 0 || spill_stopped_) return;
  // Full blocks only (all but the last), and never the newest ones.
  while (blocks_.size() - spilled_ > kResidentBlocks && spilled_ + 1 < blocks_.size()) {
    std::vector<double>& block = blocks_[spilled_];
    const std::size_t bytes = block.size() * sizeof(double);
    const off_t at = static_cast<off_t>(spilled_) * block_bytes();
    const char* p = reinterpret_cast<const char*>(block.data());
    std::size_t done = 0;
    while (done < bytes) {
      const ssize_t n = ::pwrite(spill_fd_, p + done, bytes - done, at + static_cast<off_t>(done));
      if (n <= 0) {
        if (n < 0 && errno == EINTR) continue;
        // A full disk, say: keep this block and every later one in memory
        // (no loss; the budget still counts them) and stop spilling.
        std::fprintf(stderr, "granserve: cannot spill samples to disk (%s); they stay in memory\n",
                     n < 0 ? std::strerror(errno) : "short write");
        spill_stopped_ = true;  // the file keeps what it has, for copy()
        return;
      }
      done += static_cast<std::size_t>(n);
    }
    std::vector<double>().swap(block);
    ++spilled_;
    if (budget_) budget_->add(-block_bytes());
  }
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
  spill_old_blocks();
}

void RowStore::copy(std::uint64_t first, std::uint64_t last, std::vector<double>& out) const {
  last = std::min(last, size_);
  const std::size_t w = static_cast<std::size_t>(width_);
  while (first < last) {
    const std::uint64_t b = first / kBlockRows;
    const std::uint64_t in_block = first % kBlockRows;
    const std::uint64_t n = std::min(last - first, kBlockRows - in_block);
    if (b < spilled_) {
      const std::size_t at = out.size();
      out.resize(at + n * w);
      const std::size_t bytes = n * w * sizeof(double);
      const off_t from = static_cast<off_t>(b) * block_bytes() +
                         static_cast<off_t>(in_block * w * sizeof(double));
      char* p = reinterpret_cast<char*>(out.data() + at);
      std::size_t done = 0;
      while (done < bytes) {
        const ssize_t got = ::pread(spill_fd_, p + done, bytes - done, from + static_cast<off_t>(done));
        if (got <= 0) {
          if (got < 0 && errno == EINTR) continue;
          out.resize(at);
          throw std::runtime_error(std::string("cannot read spilled samples back: ") +
                                   (got < 0 ? std::strerror(errno) : "the file is short"));
        }
        done += static_cast<std::size_t>(got);
      }
    } else {
      const std::vector<double>& block = blocks_[b];
      out.insert(out.end(), block.begin() + in_block * w, block.begin() + (in_block + n) * w);
    }
    first += n;
  }
}

}  // namespace gran
