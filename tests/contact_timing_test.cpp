// Contact onset timing (issue 14): a prediction that lands late by a known amount is measured so.
#include "eval/contact_timing.h"

#include <gtest/gtest.h>

#include <cmath>

namespace psp::eval {
namespace {

// a walk: each foot down for 0.4 s, up for 0.3 s, the right foot half a cycle later
std::vector<std::array<float, 2>> steps(int n, double fps) {
  std::vector<std::array<float, 2>> c(static_cast<size_t>(n));
  for (int t = 0; t < n; ++t)
    for (int f = 0; f < 2; ++f)
      c[size_t(t)][size_t(f)] = std::fmod(t / fps + 0.35 * f, 0.7) < 0.4 ? 1.f : 0.f;
  return c;
}

TEST(ContactTiming, MeasuresALateAndNoisyPrediction) {
  const double fps = 60;
  const int n = 600;
  const auto label = steps(n, fps);
  std::vector<std::array<double, 2>> prob(static_cast<size_t>(n));
  for (int t = 0; t < n; ++t)
    for (int f = 0; f < 2; ++f)
      prob[size_t(t)][size_t(f)] =
          t >= 6 ? 0.1 + 0.8 * label[size_t(t - 6)][size_t(f)] : 0.1;  // 100 ms late
  const ContactTiming c = contact_timing(label, prob, fps);
  EXPECT_GE(c.onsets, 26);
  EXPECT_EQ(c.matched, c.onsets);
  EXPECT_NEAR(c.median_ms(), 100, 1e-9);
  EXPECT_NEAR(c.mean_ms(), 100, 1e-9);
  // early by 2 frames, one onset missed entirely: counted as unmatched, not as a huge lag
  for (int t = 0; t < n; ++t)
    for (int f = 0; f < 2; ++f)
      prob[size_t(t)][size_t(f)] = t + 2 < n ? label[size_t(t + 2)][size_t(f)] : 0;
  for (int t = 100; t < 160; ++t) prob[size_t(t)][0] = 0;
  const ContactTiming e = contact_timing(label, prob, fps);
  EXPECT_EQ(e.matched, e.onsets - 1);
  EXPECT_NEAR(e.median_ms(), -1000.0 * 2 / fps, 1e-9);
  const ContactTiming both = pool_contact_timing({c, e});
  EXPECT_EQ(both.onsets, c.onsets + e.onsets);
  EXPECT_EQ(both.lag_ms.size(), size_t(c.matched + e.matched));
}

}  // namespace
}  // namespace psp::eval
