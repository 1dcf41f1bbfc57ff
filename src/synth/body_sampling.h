// Seeded sampling of target bodies (issue 4):
//   paper mode: the template scaled by a factor in [0.5, 1.2] (statures ~0.88-2.12 m; paper:
//   0.5-1.2); realistic mode: MPFB2 ages 3-60, both sexes, stature percentile P5-P95 from CDC,
//   through the embedded shape space (no mesh needed; IMU sites come with it).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "body/body_tables.h"
#include "body/growth.h"

namespace psp::synth {

struct BodySamplingParams {
  enum class Mode { kPaper, kRealistic } mode = Mode::kPaper;
  double scale_min = 0.5, scale_max = 1.2;  // paper mode, x template
  double height_min = 0, height_max = 0;    // cm; > 0 overrides the scale range (paper mode)
  double age_min = 3, age_max = 60;         // realistic mode, years
  double percentile_min = 5, percentile_max = 95;
  bool validate(std::string* error) const;
};

struct SampledBody {
  body::BodyShape shape;
  std::array<Vec3, kImus> imu_offsets{};
  double age = 0, percentile = 0, scale = 1;
  char sex = 'm';
  std::string describe() const;
};

/// Draws body `index` of a seeded sequence (deterministic). Realistic mode needs the CDC tables.
SampledBody sample_body(const BodySamplingParams& p, std::uint64_t seed, int index,
                        const body::GrowthTables* cdc = nullptr);

}  // namespace psp::synth
