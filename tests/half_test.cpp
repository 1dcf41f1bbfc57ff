// core/half.h: float16 conversion, exact where binary16 is exact, nearest-even otherwise
#include "core/half.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace psp {
namespace {

TEST(Half, ExactValuesRoundTripAndBitPatternsAreIeee) {
  EXPECT_EQ(float_to_half(1.0f), 0x3c00);
  EXPECT_EQ(float_to_half(-2.0f), 0xc000);
  EXPECT_EQ(float_to_half(65504.0f), 0x7bff);               // the largest finite
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -14)), 0x0400);  // the least normal
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -24)), 0x0001);  // the least subnormal
  EXPECT_EQ(float_to_half(std::ldexp(3.0f, -24)), 0x0003);
  EXPECT_EQ(float_to_half(0.0f), 0x0000);
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  for (float f : {1.0f, -2.0f, 0.5f, 65504.0f, std::ldexp(1.0f, -14), std::ldexp(5.0f, -24),
                  0.333251953125f, -1234.0f})
    EXPECT_EQ(half_to_float(float_to_half(f)), f) << f;
}

TEST(Half, RoundsToNearestEvenAndSaturatesToInfinity) {
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3c00);      // tie: down to even
  EXPECT_EQ(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);  // tie: up to even
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.1f, -11)), 0x3c01);      // above the tie
  EXPECT_EQ(float_to_half(65520.0f), 0x7c00);  // halfway past the largest finite: infinity
  EXPECT_EQ(float_to_half(65519.0f), 0x7bff);
  EXPECT_EQ(float_to_half(1e6f), 0x7c00);
  EXPECT_EQ(float_to_half(-1e6f), 0xfc00);
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -26)), 0x0000);  // under half the least subnormal
  EXPECT_TRUE(std::isinf(half_to_float(0x7c00)));
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(std::numeric_limits<float>::quiet_NaN()))));
}

TEST(Half, RelativeErrorOfNormalValuesIsAtMostHalfAnUlp) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-8, 8);
  for (int i = 0; i < 100000; ++i) {
    const float f = std::ldexp(u(rng), int(u(rng)));  // magnitudes ~2^-8 .. 2^11
    if (std::abs(f) < std::ldexp(1.0f, -14)) continue;
    EXPECT_LE(std::abs(half_to_float(float_to_half(f)) - f), std::abs(f) * std::ldexp(1.0f, -11))
        << f;
  }
}

}  // namespace
}  // namespace psp
