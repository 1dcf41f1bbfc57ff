#include "eval/contact_timing.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/percentile.h"

namespace psp::eval {

namespace {

// frames where `on(t)` rises after at least `min_off` frames off
template <typename On>
std::vector<int> onsets(int n, int min_off, On on) {
  std::vector<int> out;
  int off = 0;
  for (int t = 0; t < n; ++t) {
    if (on(t)) {
      if (off >= min_off) out.push_back(t);
      off = 0;
    } else {
      ++off;
    }
  }
  return out;
}

}  // namespace

double ContactTiming::median_ms() const {
  std::vector<double> v = lag_ms;
  return median_p99(v.begin(), v.end()).first;
}

double ContactTiming::mean_ms() const {
  return lag_ms.empty()
             ? 0
             : std::accumulate(lag_ms.begin(), lag_ms.end(), 0.0) / double(lag_ms.size());
}

ContactTiming contact_timing(const std::vector<std::array<float, 2>>& label,
                             const std::vector<std::array<double, 2>>& prob, double fps,
                             double window_s) {
  ContactTiming c;
  const int n = int(std::min(label.size(), prob.size()));
  const int min_off = std::max(1, int(std::lround(0.05 * fps)));
  const int window = int(std::lround(window_s * fps));
  for (int foot = 0; foot < 2; ++foot) {
    const auto truth =
        onsets(n, min_off, [&](int t) { return label[size_t(t)][size_t(foot)] > 0.5f; });
    const auto pred =
        onsets(n, min_off, [&](int t) { return prob[size_t(t)][size_t(foot)] > 0.5; });
    for (int t : truth) {
      ++c.onsets;
      int best = window + 1;
      for (int p : pred)
        if (std::abs(p - t) < std::abs(best)) best = p - t;
      if (std::abs(best) <= window) {
        ++c.matched;
        c.lag_ms.push_back(1000.0 * best / fps);
      }
    }
  }
  return c;
}

ContactTiming pool_contact_timing(const std::vector<ContactTiming>& per) {
  ContactTiming c;
  for (const auto& s : per) {
    c.onsets += s.onsets;
    c.matched += s.matched;
    c.lag_ms.insert(c.lag_ms.end(), s.lag_ms.begin(), s.lag_ms.end());
  }
  return c;
}

}  // namespace psp::eval
