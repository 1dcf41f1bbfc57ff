#include "body/skeleton.h"

#include <gtest/gtest.h>

namespace psp::body {
namespace {

TEST(Skeleton, ParentsPrecedeChildrenAndMatchDigest) {
  // digest 5.1 parent array
  const int ref[kNumJoints] = {-1, 0, 0, 0,  1,  2,  3,  4,  5,  6,  7,  8,
                               9,  9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(kParents[size_t(j)], ref[j]);
    EXPECT_LT(kParents[size_t(j)], j);
    EXPECT_EQ(joint_index(kJointNames[size_t(j)]), j);
    EXPECT_EQ(mirror_joint(mirror_joint(j)), j);
  }
  EXPECT_EQ(joint_index("L_Elbow"), 18);
  EXPECT_EQ(joint_index("nope"), -1);
  EXPECT_EQ(mirror_joint(kLWrist), kRWrist);
}

TEST(Skeleton, SmplReferenceMatchesDigestCumulative) {
  const BodyShape& t = smpl_reference_body();
  const auto p = t.rest_positions();
  // digest 5.2, "pos rel. pelvis" column
  EXPECT_NEAR((p[kLWrist] - p[0]).x(), 0.7223, 2e-4);
  EXPECT_NEAR((p[kLWrist] - p[0]).y(), 0.4746, 2e-4);
  EXPECT_NEAR((p[kRFoot] - p[0]).y(), -0.9564, 2e-4);
  EXPECT_NEAR((p[kHead] - p[0]).y(), 0.6190, 2e-4);
  // x = left: left joints have larger x
  EXPECT_GT(p[kLShoulder].x(), p[kRShoulder].x());
  std::string err;
  EXPECT_TRUE(t.validate(&err)) << err;
  EXPECT_NEAR(t.height, 1.779, 0.01);
}

TEST(Skeleton, TemplateIsTheEmbeddedMpfb2Adult) {
  const BodyShape& t = template_body();
  std::string err;
  EXPECT_TRUE(t.validate(&err)) << err;
  EXPECT_NE(t.name.find("mpfb2-template"), std::string::npos) << t.name;
  EXPECT_NEAR(t.height, 1.768, 0.002);  // CDC P50 stature of a 20-year-old man (176.8 cm)
  const auto p = t.rest_positions();
  EXPECT_GT(p[kLShoulder].x(), 0.1);  // x = left
  EXPECT_GT(p[kHead].y(), 1.4);
  EXPECT_LT(std::abs(p[kLElbow].y() - p[kLShoulder].y()), 0.01);  // arms horizontal: a T-pose
}

TEST(Skeleton, SolesTouchTheFloorAtRest) {
  const BodyShape& t = template_body();
  const auto p = t.rest_positions();
  for (int side = 0; side < 2; ++side) {
    // the embedded tables keep 9 significant digits
    EXPECT_NEAR(p[side ? kRAnkle : kLAnkle].y() + t.feet[size_t(side)].heel_j.y(), 0.0, 1e-8);
    EXPECT_NEAR(p[side ? kRFoot : kLFoot].y() + t.feet[size_t(side)].toe_j.y(), 0.0, 1e-8);
  }
}

TEST(Skeleton, BoneLengthsAndHeightScalingFollowEq1) {
  const BodyShape& t = template_body();
  const BoneLengths b = bone_lengths(t);
  EXPECT_NEAR(bone_lengths(smpl_reference_body())[kLKnee - 1], Vec3(0.0435, -0.3865, 0.0080).norm(),
              1e-12);
  EXPECT_NEAR(b[kLKnee - 1], t.offsets[kLKnee].norm(), 1e-15);
  for (double h : {0.8, 1.1, 1.53, 2.0}) {
    const BodyShape s = scale_to_height(t, h);
    EXPECT_NEAR(s.height, h, 1e-12);
    const BoneLengths bs = bone_lengths(s);
    EXPECT_LT((bs - b * (h / t.height)).norm(), 1e-12);  // Bone = h / h_s * Bone_s
    const auto p = s.rest_positions();
    EXPECT_NEAR(p[kHead].y() + s.head_top, h, 1e-8);
    EXPECT_NEAR(leg_length(s), leg_length(t) * h / t.height, 1e-12);
  }
}

TEST(Skeleton, ValidateRejectsBrokenShapes) {
  BodyShape s = template_body();
  s.offsets[kLKnee] = Vec3::Zero();
  std::string err;
  EXPECT_FALSE(s.validate(&err));
  EXPECT_NE(err.find("L_Knee"), std::string::npos);
  s = template_body();
  s.height = -1;
  EXPECT_FALSE(s.validate(&err));
  s = template_body();
  s.offsets[3].x() = std::nan("");
  EXPECT_FALSE(s.validate(&err));
}

}  // namespace
}  // namespace psp::body
