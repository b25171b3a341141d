// core/util/format.h: shortest() reads back as the same double, for random
// doubles over the whole range, the subnormals, the signed zeros, the
// infinities and NaN; significant() gives the digits asked for and "n/a" for
// what is not a number.
#include "core/util/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

namespace gran {
namespace {

double read_back(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

TEST(Format, ShortestReadsBackAsTheSameDouble) {
  std::mt19937_64 rng(11);
  for (int k = 0; k < 200000; ++k) {
    // Every bit pattern but the NaNs: the whole range, subnormals included.
    std::uint64_t bits = rng();
    double x;
    std::memcpy(&x, &bits, sizeof x);
    if (std::isnan(x)) continue;
    const std::string s = shortest(x);
    const double y = read_back(s);
    ASSERT_EQ(std::memcmp(&x, &y, sizeof x), 0) << s;
  }
  for (double x : {0.0, -0.0, std::numeric_limits<double>::denorm_min(),
                   std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest()}) {
    const double y = read_back(shortest(x));
    EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0) << shortest(x);
  }
  EXPECT_EQ(shortest(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(shortest(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_TRUE(std::isnan(read_back(shortest(std::nan("")))));
}

TEST(Format, ShortestIsTheTextAUserWrote) {
  EXPECT_EQ(shortest(41.2), "41.2");
  EXPECT_EQ(shortest(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(shortest(1e-300), "1e-300");
  EXPECT_EQ(shortest(47.0), "47");
}

TEST(Format, SignificantGivesTheDigitsAskedFor) {
  EXPECT_EQ(significant(23.39551), "23.4");
  EXPECT_EQ(significant(23.39551, 5), "23.396");
  EXPECT_EQ(significant(0.000123456, 2), "0.00012");
  EXPECT_EQ(significant(std::nan("")), "n/a");
  EXPECT_EQ(significant(std::numeric_limits<double>::infinity()), "n/a");
}

}  // namespace
}  // namespace gran
