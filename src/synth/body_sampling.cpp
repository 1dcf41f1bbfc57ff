#include "synth/body_sampling.h"

#include <fmt/format.h>

#include <random>

#include "core/error.h"

namespace psp::synth {

bool BodySamplingParams::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(scale_min > 0.2 && scale_min <= scale_max && scale_max < 2))
    return fail("scale range must lie in (0.2, 2)");
  if (height_min != 0 || height_max != 0)
    if (!(height_min >= 50 && height_min <= height_max && height_max <= 250))
      return fail("height range must lie in 50..250 cm");
  if (!(age_min >= 1 && age_min <= age_max && age_max <= 90))
    return fail("age range must lie in 1..90 years");
  if (!(percentile_min > 0 && percentile_min <= percentile_max && percentile_max < 100))
    return fail("percentiles must lie in (0, 100)");
  return true;
}

std::string SampledBody::describe() const {
  return fmt::format("{} ({:.3f} m, age {:.1f}, sex {}, P{:.0f}, scale {:.3f})", shape.name,
                     shape.height, age, sex, percentile, scale);
}

SampledBody sample_body(const BodySamplingParams& p, std::uint64_t seed, int index,
                        const body::GrowthTables* cdc) {
  std::string err;
  if (!p.validate(&err)) throw Error("body sampling: " + err);
  std::mt19937_64 rng(seed * 1000003ULL + std::uint64_t(index));
  std::uniform_real_distribution<double> u(0, 1);
  SampledBody b;
  const body::BodyTables& t = body::embedded_tables();
  if (p.mode == BodySamplingParams::Mode::kPaper) {
    const double h0 = t.template_body.shape.height;
    double lo = p.scale_min, hi = p.scale_max;
    if (p.height_max > 0) {
      lo = p.height_min / 100 / h0;
      hi = p.height_max / 100 / h0;
    }
    b.scale = lo + (hi - lo) * u(rng);
    b.shape = body::scale_to_height(t.template_body.shape, b.scale * h0);
    for (int k = 0; k < kImus; ++k)
      b.imu_offsets[size_t(k)] = t.template_body.imu_offsets[size_t(k)] * b.scale;
    b.age = 30;
    return b;
  }
  if (!cdc)
    throw Error(
        "realistic body sampling needs the CDC growth tables (../shared/data/anthropometry)");
  b.age = p.age_min + (p.age_max - p.age_min) * u(rng);
  b.sex = u(rng) < 0.5 ? 'f' : 'm';
  b.percentile = p.percentile_min + (p.percentile_max - p.percentile_min) * u(rng);
  const double h = cdc->stature_cm(b.sex, std::min(b.age, 20.0), b.percentile) / 100;
  const body::ShapeSample s = body::shape_space_body(t, b.age, b.sex, h);
  b.shape = s.shape;
  b.imu_offsets = s.imu_offsets;
  b.scale = h / t.template_body.shape.height;
  return b;
}

}  // namespace psp::synth
