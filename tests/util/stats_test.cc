// Quantiles (util/stats.h).
#include "util/stats.h"

#include <gtest/gtest.h>

#include <vector>

namespace plcr {
namespace {

TEST(Stats, QuantileInterpolatesBetweenRanks) {
  const std::vector<double> v = {5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(Quantile(v, 0.0), 1);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.5), 3);
  EXPECT_DOUBLE_EQ(Quantile(v, 1.0), 5);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.125), 1.5);
  EXPECT_DOUBLE_EQ(Quantile({2, 4}, 0.5), 3);
  EXPECT_DOUBLE_EQ(Quantile({7}, 0.95), 7);
  EXPECT_DOUBLE_EQ(Quantile({}, 0.5), 0);
}

}  // namespace
}  // namespace plcr
