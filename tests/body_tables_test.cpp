// The embedded body tables: no data folder needed.
#include "body/body_tables.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace psp::body {
namespace {

TEST(BodyTables, TemplateIsCompleteAndConsistent) {
  const BodyTables& t = embedded_tables();
  const ShapeSample& s = t.template_body;
  std::string err;
  ASSERT_TRUE(s.shape.validate(&err)) << err;
  double sum = 0;
  for (const auto& seg : t.template_segments) {
    EXPECT_GE(seg.mass, 0.0);
    EXPECT_TRUE(seg.inertia.isApprox(seg.inertia.transpose()));
    sum += seg.mass;
  }
  EXPECT_NEAR(sum, s.mass, 1e-6 * s.mass);
  EXPECT_GT(s.mass, 50);
  EXPECT_LT(s.mass, 90);
  for (int k = 0; k < kImus; ++k) EXPECT_GE(t.imu_vertices[size_t(k)], 0);
}

TEST(BodyTables, ShapeSpaceGivesChildrenTheirOwnProportions) {
  const BodyTables& t = embedded_tables();
  const ShapeSample kid = shape_space_body(t, 3, 'm');
  const ShapeSample man = shape_space_body(t, 30, 'm');
  EXPECT_NEAR(kid.shape.height, 0.95, 0.02);  // CDC P50 at 3 y
  EXPECT_NEAR(man.shape.height, 1.768, 0.002);
  auto leg_ratio = [](const ShapeSample& s) { return leg_length(s.shape) / s.shape.height; };
  EXPECT_LT(leg_ratio(kid), leg_ratio(man) - 0.02);  // shorter legs for the height
  EXPECT_GT(kid.shape.head_top / kid.shape.height, man.shape.head_top / man.shape.height);
  // a requested height is met; mass grows with it
  const ShapeSample tall = shape_space_body(t, 10, 'f', 1.50),
                    small = shape_space_body(t, 10, 'f', 1.30);
  EXPECT_NEAR(tall.shape.height, 1.50, 1e-9);
  EXPECT_GT(tall.mass, small.mass);
  std::string err;
  EXPECT_TRUE(small.shape.validate(&err)) << err;
  // the left forearm sensor sits towards the wrist (+x in the T-pose), the shank one below the knee
  EXPECT_GT(kid.imu_offsets[0].x(), 0.0);
  EXPECT_LT(kid.imu_offsets[2].y(), 0.0);
}

TEST(BodyTables, BadParametersThrow) {
  const BodyTables& t = embedded_tables();
  EXPECT_THROW(shape_space_body(t, 200, 'm'), Error);
  EXPECT_THROW(shape_space_body(t, 10, 'x'), Error);
  EXPECT_THROW(shape_space_body(t, 10, 'f', -5), Error);
}

TEST(BodyTables, PaperModeScalesMassesByTheCube) {
  const auto a = template_segments_at(template_body().height);
  const auto b = template_segments_at(template_body().height / 2);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(b[size_t(j)].mass, a[size_t(j)].mass / 8, 1e-12);
    EXPECT_NEAR(b[size_t(j)].inertia(0, 0), a[size_t(j)].inertia(0, 0) / 32, 1e-12);
  }
}

}  // namespace
}  // namespace psp::body
