#include "body/body_tables.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "body/generated/body_tables_data.h"
#include "core/error.h"

namespace psp::body {

std::array<double, kPackedSize> pack(const ShapeSample& s) {
  std::array<double, kPackedSize> v{};
  int k = 0;
  for (const Vec3& o : s.shape.offsets)
    for (int c = 0; c < 3; ++c) v[size_t(k++)] = o[c];
  for (const FootPoints& f : s.shape.feet)
    for (const Vec3* p : {&f.heel_j, &f.toe_j})
      for (int c = 0; c < 3; ++c) v[size_t(k++)] = (*p)[c];
  v[size_t(k++)] = s.shape.head_top;
  v[size_t(k++)] = s.shape.height;
  for (double m : s.segment_mass) v[size_t(k++)] = m;
  v[size_t(k++)] = s.mass;
  for (const Vec3& o : s.imu_offsets)
    for (int c = 0; c < 3; ++c) v[size_t(k++)] = o[c];
  return v;
}

ShapeSample unpack(const double* v, const std::string& name) {
  ShapeSample s;
  s.shape.name = name;
  int k = 0;
  for (Vec3& o : s.shape.offsets)
    for (int c = 0; c < 3; ++c) o[c] = v[k++];
  for (FootPoints& f : s.shape.feet)
    for (Vec3* p : {&f.heel_j, &f.toe_j})
      for (int c = 0; c < 3; ++c) (*p)[c] = v[k++];
  s.shape.head_top = v[k++];
  s.shape.height = v[k++];
  for (double& m : s.segment_mass) m = v[k++];
  s.mass = v[k++];
  for (Vec3& o : s.imu_offsets)
    for (int c = 0; c < 3; ++c) o[c] = v[k++];
  return s;
}

const BodyTables& embedded_tables() {
  static const BodyTables t = [] {
    namespace g = generated;
    if (g::kNumAges > 0 && g::kPacked != kPackedSize)
      throw Error(
          "src/body/generated/body_tables_data.cpp was written for another layout: regenerate it "
          "with psp body-tables");
    BodyTables b;
    b.template_body = unpack(g::kTemplate, "mpfb2-template-m-30y-177cm");
    for (int j = 0; j < kNumJoints; ++j) {
      const double* s = g::kTemplateSegments + 10 * j;
      SegmentInertia& seg = b.template_segments[size_t(j)];
      seg.mass = s[0];
      seg.com_j = Vec3(s[1], s[2], s[3]);
      seg.inertia << s[4], s[7], s[8], s[7], s[5], s[9], s[8], s[9], s[6];
    }
    for (int k = 0; k < kImus; ++k) {
      b.imu_vertices[size_t(k)] = g::kImuVertices[k];
      b.template_imu_offsets[size_t(k)] =
          Vec3(g::kImuOffsets[3 * k], g::kImuOffsets[3 * k + 1], g::kImuOffsets[3 * k + 2]);
    }
    b.ages.assign(g::kAges, g::kAges + g::kNumAges);
    for (int sx = 0; sx < 2; ++sx) {
      for (int a = 0; a < g::kNumAges; ++a) {
        b.p50_height[sx].push_back(g::kP50Height[sx * g::kNumAges + a]);
        std::array<double, kPackedSize> p50, pm;
        std::copy_n(g::kAtP50 + size_t(sx * g::kNumAges + a) * kPackedSize, kPackedSize,
                    p50.begin());
        std::copy_n(g::kPerMetre + size_t(sx * g::kNumAges + a) * kPackedSize, kPackedSize,
                    pm.begin());
        b.at_p50[sx].push_back(p50);
        b.per_metre[sx].push_back(pm);
      }
    }
    return b;
  }();
  return t;
}

ShapeSample shape_space_body(const BodyTables& t, double age, char sex, double height_m) {
  if (t.ages.empty())
    throw Error("the body tables hold no shape space (regenerate with psp body-tables)");
  if (!(age >= 1 && age <= 90)) throw Error(fmt::format("age {} y is outside 1..90", age));
  if (sex != 'm' && sex != 'f') throw Error(fmt::format("sex '{}' is not f or m", sex));
  if (height_m != 0 && !(height_m >= 0.5 && height_m <= 2.5))
    throw Error(fmt::format("height {} m is outside 0.5..2.5", height_m));
  const int s = sex == 'm' ? 0 : 1;
  const double a = std::clamp(age, t.ages.front(), t.ages.back());
  size_t i = size_t(std::upper_bound(t.ages.begin(), t.ages.end(), a) - t.ages.begin());
  i = std::clamp<size_t>(i, 1, t.ages.size() - 1);
  const double u = (a - t.ages[i - 1]) / (t.ages[i] - t.ages[i - 1]);
  const double h50 = (1 - u) * t.p50_height[s][i - 1] + u * t.p50_height[s][i];
  const double dh = height_m > 0 ? height_m - h50 : 0.0;
  std::array<double, kPackedSize> v;
  for (int k = 0; k < kPackedSize; ++k)
    v[size_t(k)] =
        (1 - u) * (t.at_p50[s][i - 1][size_t(k)] + dh * t.per_metre[s][i - 1][size_t(k)]) +
        u * (t.at_p50[s][i][size_t(k)] + dh * t.per_metre[s][i][size_t(k)]);
  ShapeSample out =
      unpack(v.data(), fmt::format("shape-space-{}-{:g}y-{:.0f}cm", sex, age, 100 * (h50 + dh)));
  out.shape.height = h50 + dh;  // exact by construction
  return out;
}

std::array<SegmentInertia, kNumJoints> template_segments_at(double height_m) {
  const BodyTables& t = embedded_tables();
  const double k = height_m / t.template_body.shape.height;
  auto segs = t.template_segments;
  for (auto& s : segs) {
    s.mass *= k * k * k;
    s.com_j *= k;
    s.inertia *= std::pow(k, 5);
  }
  return segs;
}

}  // namespace psp::body
