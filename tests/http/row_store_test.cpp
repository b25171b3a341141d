// A session's rows: every row comes back as it was appended, whether it is
// held in memory or spilled to disk; the series budget counts only what is
// in memory; a spill that cannot be written keeps the rows in memory.
#include "server/sessions/row_store.h"

#include <sys/resource.h>

#include <gtest/gtest.h>

#include <csignal>
#include <cstdint>
#include <vector>

namespace gran {
namespace {

constexpr int kWidth = 5;

/// Rows [first, first + n): value of (row r, column c) is r * kWidth + c.
std::vector<double> rows(std::uint64_t first, std::uint64_t n) {
  std::vector<double> v;
  for (std::uint64_t r = first; r < first + n; ++r) {
    for (int c = 0; c < kWidth; ++c) v.push_back(static_cast<double>(r * kWidth + c));
  }
  return v;
}

void expect_rows(const RowStore& store, std::uint64_t first, std::uint64_t last) {
  std::vector<double> out;
  store.copy(first, last, out);
  EXPECT_EQ(out, rows(first, last - first)) << "rows " << first << ".." << last;
}

TEST(RowStore, SpillsOldBlocksAndReadsThemBack) {
  auto budget = std::make_shared<SeriesBudget>(1ull << 40);
  RowStore store(kWidth);
  store.set_budget(budget);
  ASSERT_EQ(store.enable_spill(""), "");
  const std::uint64_t n = 200 * RowStore::kBlockRows + 123;  // 200 full blocks and a part
  for (std::uint64_t at = 0; at < n; at += 10007) store.append(rows(at, std::min<std::uint64_t>(10007, n - at)));
  ASSERT_EQ(store.size(), n);
  // Only the newest blocks stay in memory, and only they count.
  EXPECT_LE(store.resident_blocks(), RowStore::kResidentBlocks + 1);
  EXPECT_EQ(store.spilled_blocks() + store.resident_blocks(), 201u);
  const std::int64_t block = RowStore::kBlockRows * kWidth * sizeof(double);
  EXPECT_EQ(budget->used(), static_cast<std::int64_t>(store.resident_blocks()) * block);
  // Every row, and ranges inside a spilled block and across the boundary.
  expect_rows(store, 0, n);
  expect_rows(store, 5, 17);
  const std::uint64_t edge = store.spilled_blocks() * RowStore::kBlockRows;
  expect_rows(store, edge - 100, edge + 100);
  // Cleared, the store starts again from row 0 (the file is reused).
  store.clear(kWidth);
  EXPECT_EQ(budget->used(), 0);
  store.append(rows(0, 70 * RowStore::kBlockRows));
  expect_rows(store, 0, 70 * RowStore::kBlockRows);
}

TEST(RowStore, WithoutASpillFileEveryRowStaysInMemory) {
  RowStore store(kWidth);
  const std::string why = store.enable_spill("/nonexistent/granserve");
  EXPECT_NE(why.find("/nonexistent/granserve"), std::string::npos) << why;
  store.append(rows(0, 80 * RowStore::kBlockRows));
  EXPECT_EQ(store.spilled_blocks(), 0u);
  expect_rows(store, 0, 80 * RowStore::kBlockRows);
}

TEST(RowStore, AFailedSpillKeepsTheRowsInMemory) {
  // A file size limit of 5 blocks stands for a full disk: the sixth write
  // fails (EFBIG; SIGXFSZ ignored), spilling stops, and the rows that did
  // not fit stay in memory. Nothing is lost.
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 5 * RowStore::kBlockRows * kWidth * sizeof(double);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  RowStore store(kWidth);
  ASSERT_EQ(store.enable_spill(""), "");
  store.append(rows(0, 100 * RowStore::kBlockRows));
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  EXPECT_EQ(store.spilled_blocks(), 5u);
  EXPECT_EQ(store.resident_blocks(), 95u);
  expect_rows(store, 0, 100 * RowStore::kBlockRows);
}

}  // namespace
}  // namespace gran
