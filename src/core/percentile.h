// Percentiles of timings and lags (one rule everywhere: nearest rank from below, so the median of
// n values is the (n / 2)-th smallest and p99 the floor(0.99 n)-th).
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>

namespace psp {

/// Index of the p-th percentile (p in 0..100) among n >= 1 sorted values.
inline std::size_t percentile_index(std::size_t n, int p) {
  return std::min(n - 1, n * std::size_t(p) / 100);
}

/// The median and the 99th percentile of [first, last) (sorted in place); {0, 0} if empty.
template <class It>
std::pair<double, double> median_p99(It first, It last) {
  const std::size_t n = std::size_t(last - first);
  if (n == 0) return {0, 0};
  std::sort(first, last);
  return {double(first[percentile_index(n, 50)]), double(first[percentile_index(n, 99)])};
}

}  // namespace psp
