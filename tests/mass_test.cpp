// Mass properties and growth maths on synthetic input (no data needed).
#include <gtest/gtest.h>

#include "body/growth.h"
#include "body/mass_properties.h"
#include "core/error.h"

namespace psp::body {
namespace {

// an axis-aligned box [x0,x1]x[y0,y1]x[z0,z1] as 6 outward quads, all weighted to one joint
BodyMesh box(const Vec3& lo, const Vec3& hi, int joint) {
  BodyMesh m;
  for (int i = 0; i < 8; ++i)
    m.rest.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  m.faces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  m.skin.joint.assign(8, {joint, 0, 0, 0});
  m.skin.weight.assign(8, {1.0, 0, 0, 0});
  return m;
}

TEST(MassProperties, BoxMassComAndInertia) {
  const Vec3 lo(-0.1, 0.2, -0.05), hi(0.2, 0.8, 0.05);
  const BodyMesh m = box(lo, hi, kSpine2);
  BodyShape shape = smpl_reference_body();
  MassParams p;
  p.voxel_m = 0.01;
  const MassProperties mp = mass_properties(m, shape, p);
  const Vec3 d = hi - lo;
  const double mass = 985.0 * d.prod();
  EXPECT_NEAR(mp.mass, mass, 0.01 * mass);
  EXPECT_NEAR(mesh_volume(m.rest, m.faces), d.prod(), 1e-12);
  const SegmentInertia& s = mp.segments[kSpine2];
  EXPECT_NEAR(s.mass, mp.mass, 1e-9);
  const Vec3 com = 0.5 * (lo + hi) - shape.rest_positions()[kSpine2];
  EXPECT_LT((s.com_j - com).norm(), 1e-3);
  // a uniform box: I_xx = m (dy^2 + dz^2) / 12, ...
  EXPECT_NEAR(s.inertia(0, 0), mass * (d.y() * d.y() + d.z() * d.z()) / 12, 0.03 * s.inertia(0, 0));
  EXPECT_NEAR(s.inertia(1, 1), mass * (d.x() * d.x() + d.z() * d.z()) / 12, 0.03 * s.inertia(1, 1));
  EXPECT_NEAR(s.inertia(2, 2), mass * (d.x() * d.x() + d.y() * d.y()) / 12, 0.03 * s.inertia(2, 2));
  EXPECT_NEAR(s.inertia(0, 1), 0.0, 1e-6);
  EXPECT_EQ(mp.odd_columns, 0);
}

TEST(MassProperties, BadParamsThrow) {
  const BodyMesh m = box(Vec3::Zero(), Vec3::Ones() * 0.1, 0);
  MassParams p;
  p.voxel_m = 1.0;
  EXPECT_THROW(mass_properties(m, smpl_reference_body(), p), Error);
}

TEST(Growth, NormalQuantileAndLms) {
  EXPECT_NEAR(normal_quantile(50), 0.0, 1e-9);
  EXPECT_NEAR(normal_quantile(97.5), 1.959964, 1e-5);
  EXPECT_NEAR(normal_quantile(5), -1.644854, 1e-5);
  EXPECT_NEAR(normal_quantile(0.5), -2.575829, 1e-5);
  const LmsRow r{240, 1.167279219, 176.8492322, 0.040369574};  // CDC statage, boys 20 y
  EXPECT_NEAR(lms_value(r, 0), 176.8492322, 1e-9);
  EXPECT_NEAR(lms_value(r, normal_quantile(95)), 188.5290125, 0.01);  // the table's P95
  EXPECT_THROW(normal_quantile(0), Error);
}

}  // namespace
}  // namespace psp::body
