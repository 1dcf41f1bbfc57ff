// The MPFB2 body model (needs ../shared/data: skipped with a message otherwise).
#include "body/body_model.h"

#include <gtest/gtest.h>

#include "body/body_tables.h"
#include "body/growth.h"
#include "body/imu_sites.h"
#include "body/mass_properties.h"
#include "body/skinning.h"
#include "core/error.h"
#include "io/data_dir.h"
#include "test_util.h"

namespace psp::body {
namespace {

struct Data {
  std::shared_ptr<const Mpfb2Assets> assets;
  GrowthTables cdc;
};

const Data* data() {
  static const Data* d = []() -> const Data* {
    try {
      const std::string dir = io::resolve_data_dir();
      auto* out = new Data{Mpfb2Assets::load(dir + "/body/mpfb2"),
                           GrowthTables::load(dir + "/anthropometry/cdc-growth-2000")};
      return out;
    } catch (const Error&) {
      return nullptr;
    }
  }();
  return d;
}

#define NEED_DATA() \
  if (!data()) GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped"

BodyModel make(double age, char sex, double height_cm) {
  BodyParams p;
  p.age_years = age;
  p.sex = sex;
  p.height_cm = height_cm;
  return build_body(*data()->assets, p);
}

TEST(BodyModel, MeetsCdcStatureAndShowsChildProportions) {
  NEED_DATA();
  double head_ratio_2y = 0, head_ratio_40y = 0;
  for (double age : {2.0, 4.0, 6.0, 8.0, 10.0, 14.0, 20.0, 40.0})
    for (char sex : {'f', 'm'}) {
      const double want = data()->cdc.stature_cm(sex, std::min(age, 20.0));
      const BodyModel m = make(age, sex, want);
      ASSERT_NEAR(100 * measure_stature(m.mesh.rest), want, 1.0) << age << sex;
      ASSERT_NEAR(100 * m.shape.height, want, 1.0);
      std::string err;
      ASSERT_TRUE(m.shape.validate(&err)) << err;
      const double head = measure_head_height(m);
      if (age == 2 && sex == 'm') head_ratio_2y = head / m.shape.height;
      if (age == 40 && sex == 'm') head_ratio_40y = head / m.shape.height;
    }
  // children are not scaled adults: the head is about 1/5.7 of stature at 2 y, 1/7.6 in adults
  EXPECT_GT(head_ratio_2y, 1 / 6.0);
  EXPECT_LT(head_ratio_40y, 1 / 7.0);
}

TEST(BodyModel, RestPoseSkinningReproducesTheRestMesh) {
  NEED_DATA();
  const BodyModel m = make(6, 'f', 115);
  std::array<Mat3, kNumJoints> R;
  R.fill(Mat3::Identity());
  std::vector<Vec3> out;
  pose_mesh(m, R.data(), m.shape.offsets[0], out);
  ASSERT_EQ(out.size(), m.mesh.rest.size());
  double worst = 0;
  for (size_t i = 0; i < out.size(); ++i) worst = std::max(worst, (out[i] - m.mesh.rest[i]).norm());
  EXPECT_LT(worst, 1e-12);
}

TEST(BodyModel, RotatingAJointMovesOnlyItsSubtree) {
  NEED_DATA();
  const BodyModel m = make(30, 'm', 0);
  for (int joint : {int(kLElbow), int(kRKnee), int(kNeck)}) {
    std::array<Mat3, kNumJoints> R;
    R.fill(Mat3::Identity());
    R[size_t(joint)] = so3_exp(Vec3(0.4, 0.3, -0.5));
    std::vector<Vec3> out;
    pose_mesh(m, R.data(), m.shape.offsets[0], out);
    std::array<bool, kNumJoints> in_subtree{};
    for (int j = 0; j < kNumJoints; ++j)
      for (int a = j; a >= 0; a = kParents[size_t(a)])
        if (a == joint) in_subtree[size_t(j)] = true;
    int moved = 0;
    for (size_t i = 0; i < out.size(); ++i) {
      bool weighted = false;
      for (int k = 0; k < 4; ++k)
        weighted |= m.mesh.skin.weight[i][size_t(k)] > 0 &&
                    in_subtree[size_t(m.mesh.skin.joint[i][size_t(k)])];
      const bool did_move = (out[i] - m.mesh.rest[i]).norm() > 1e-12;
      ASSERT_EQ(did_move, weighted) << "vertex " << i << " joint " << kJointNames[size_t(joint)];
      moved += did_move;
    }
    EXPECT_GT(moved, 100);
  }
}

TEST(BodyModel, BadParametersAreClearErrors) {
  NEED_DATA();
  auto msg = [](BodyParams p) {
    try {
      build_body(*data()->assets, p);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  BodyParams p;
  p.age_years = 200;
  EXPECT_NE(msg(p).find("age 200"), std::string::npos);
  p = {};
  p.height_cm = -5;
  EXPECT_NE(msg(p).find("height -5"), std::string::npos);
  p = {};
  p.sex = 'x';
  EXPECT_NE(msg(p).find("sex 'x'"), std::string::npos);
  EXPECT_THROW(Mpfb2Assets::load("/nonexistent/mpfb2"), Error);
}

TEST(BodyModel, ShapeSpaceReproducesFullBodiesWithinOneCentimetre) {
  NEED_DATA();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> age(2, 60), pct(5, 95);
  for (int i = 0; i < 8; ++i) {
    const char sex = i % 2 ? 'f' : 'm';
    const double a = age(rng), h = data()->cdc.stature_cm(sex, std::min(a, 20.0), pct(rng));
    const BodyModel full = make(a, sex, h);
    const ShapeSample fit = shape_space_body(embedded_tables(), a, sex, h / 100);
    const auto pf = full.shape.rest_positions(), pq = fit.shape.rest_positions();
    for (int j = 0; j < kNumJoints; ++j)
      ASSERT_LT((pf[size_t(j)] - pq[size_t(j)]).norm(), 0.01) << a << sex << j;
  }
}

TEST(BodyModel, EmbeddedTemplateMatchesItsSource) {
  NEED_DATA();
  const BodyModel m = make(30, 'm', data()->cdc.stature_cm('m', 20));
  const auto a = m.shape.rest_positions(), b = template_body().rest_positions();
  for (int j = 0; j < kNumJoints; ++j) EXPECT_LT((a[size_t(j)] - b[size_t(j)]).norm(), 1e-6);
}

TEST(BodyModel, ImuSitesSitOnTheirBonesForEveryAge) {
  NEED_DATA();
  const auto& v = embedded_tables().imu_vertices;
  for (double age : {3.0, 10.0, 30.0}) {
    const BodyModel m = make(age, 'f', 0);
    const auto sites = imu_sites(m, v);
    for (int k = 0; k < kImus; ++k) {
      const int vi = sites[size_t(k)].vertex;
      EXPECT_EQ(m.mesh.skin.joint[size_t(vi)][0], kImuJoints[size_t(k)])
          << kImuNames[size_t(k)] << " at " << age;
      EXPECT_LT(sites[size_t(k)].offset_j.norm(), 0.2 * m.shape.height + 0.05);
    }
    // the forearm site is near the wrist, the shank site near the knee
    const auto J = m.shape.rest_positions();
    const Vec3 fa = m.mesh.rest[size_t(v[0])];
    EXPECT_LT((fa - J[kLWrist]).norm(), (fa - J[kLElbow]).norm());
    const Vec3 sh = m.mesh.rest[size_t(v[2])];
    EXPECT_LT((sh - J[kLKnee]).norm(), (sh - J[kLAnkle]).norm());
  }
}

TEST(BodyModel, AdultSegmentMassesAreNearTheTables) {
  NEED_DATA();
  const BodyModel m = make(30, 'm', 176.8);
  const MassProperties mp = mass_properties(m.mesh, m.shape);
  EXPECT_EQ(mp.odd_columns, 0);  // a closed surface
  EXPECT_NEAR(mp.volume_m3, mesh_volume(m.mesh.rest, m.mesh.faces), 0.01 * mp.volume_m3);
  const auto g = group_mass_percent(mp);
  // Zatsiorsky-Seluyanov (male): head+neck 6.94, trunk 43.46, thigh 14.16, shank 4.33 (%)
  EXPECT_NEAR(g[size_t(SegmentGroup::kHeadNeck)], 6.94, 2.0);
  EXPECT_NEAR(g[size_t(SegmentGroup::kTrunk)], 43.46, 5.0);
  EXPECT_NEAR(g[size_t(SegmentGroup::kThigh)], 14.16, 4.0);
  EXPECT_NEAR(g[size_t(SegmentGroup::kShank)], 4.33, 1.5);
}

}  // namespace
}  // namespace psp::body
