#include "scrollgrid/base/latency.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace scrollgrid {
namespace {

// Nearest rank on a sorted copy: the definition the statistics follow.
double naivePercentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  std::size_t rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  rank = std::clamp<std::size_t>(rank, 1, v.size());
  return v[rank - 1];
}

TEST(LatencyStats, PercentilesEqualSortedNearestRank) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t window = 1 + rng() % 64;
    const int n = 1 + static_cast<int>(rng() % 200);
    LatencyStats s(window);
    std::vector<double> all;
    std::exponential_distribution<double> dist(0.3);
    for (int i = 0; i < n; ++i) {
      all.push_back(dist(rng));
      s.add(all.back());
    }
    const std::vector<double> last(all.end() - std::min<std::ptrdiff_t>(n, window), all.end());
    for (double p : {1.0, 50.0, 90.0, 99.0, 100.0}) EXPECT_EQ(s.percentile(p), naivePercentile(last, p));
    EXPECT_EQ(s.max(), *std::max_element(last.begin(), last.end()));
    EXPECT_EQ(s.count(), static_cast<std::uint64_t>(n));
  }
}

TEST(LatencyStats, RejectsNanInfiniteAndNegative) {
  LatencyStats s;
  s.add(std::nan(""));
  s.add(-1.0);
  s.add(1.0 / 0.0);
  EXPECT_TRUE(s.empty());
  EXPECT_EQ(s.rejected(), 3u);
  EXPECT_EQ(s.percentile(99), 0.0);
  s.add(2.5);
  EXPECT_EQ(s.percentile(50), 2.5);
  EXPECT_EQ(s.count(), 1u);
}

}  // namespace
}  // namespace scrollgrid
