#pragma once
// Latency statistics over a sliding window of the latest samples: count, mean, max and percentiles
// (nearest rank). Used by the services for transport and end-to-end latencies and by the transport
// latency tool.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "scrollgrid/base/check.h"

namespace scrollgrid {

class LatencyStats {
 public:
  explicit LatencyStats(std::size_t window = 4096) : window_(window) {
    SCROLLGRID_CHECK(window > 0, "LatencyStats: the window holds at least one sample");
  }

  // A sample in milliseconds; NaN and negative values (clock skew between hosts) are counted apart.
  void add(double ms) {
    if (!(ms >= 0.0) || std::isinf(ms)) {
      ++rejected_;
      return;
    }
    if (samples_.size() < window_) {
      samples_.push_back(ms);
    } else {
      samples_[next_] = ms;
    }
    next_ = (next_ + 1) % window_;
    ++count_;
  }

  std::uint64_t count() const { return count_; }        // all accepted samples, also those out of the window
  std::uint64_t rejected() const { return rejected_; }  // NaN, infinite or negative
  bool empty() const { return samples_.empty(); }

  // Nearest-rank percentile (0 < p <= 100) of the window; 0 when empty.
  double percentile(double p) const {
    if (samples_.empty()) return 0.0;
    std::vector<double> s = samples_;
    const double rank = std::ceil(p / 100.0 * static_cast<double>(s.size()));
    const std::size_t k = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(s.size()))) - 1;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(k), s.end());
    return s[k];
  }
  double mean() const {
    double sum = 0.0;
    for (double v : samples_) sum += v;
    return samples_.empty() ? 0.0 : sum / static_cast<double>(samples_.size());
  }
  double max() const { return samples_.empty() ? 0.0 : *std::max_element(samples_.begin(), samples_.end()); }

 private:
  std::size_t window_;
  std::vector<double> samples_;
  std::size_t next_ = 0;
  std::uint64_t count_ = 0, rejected_ = 0;
};

}  // namespace scrollgrid
