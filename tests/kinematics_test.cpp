#include "body/kinematics.h"

#include <gtest/gtest.h>

#include "test_util.h"

namespace psp::body {
namespace {

TEST(Kinematics, IdentityPoseGivesRestPositions) {
  const BodyShape& t = template_body();
  std::array<Mat3, kNumJoints> R;
  R.fill(Mat3::Identity());
  FkFrame fk;
  forward_kinematics(t, R.data(), t.offsets[0], fk);
  const auto rest = t.rest_positions();
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_LT((fk.p_wj[size_t(j)] - rest[size_t(j)]).norm(), 1e-12);
    EXPECT_TRUE(fk.R_wj[size_t(j)].isIdentity(1e-12));
  }
}

TEST(Kinematics, RootRotationRotatesTheWholeBody) {
  const BodyShape& t = template_body();
  std::array<Mat3, kNumJoints> R;
  R.fill(Mat3::Identity());
  R[0] = axis_rotation(1, M_PI / 2);  // turn left: forward (+z) becomes +x
  FkFrame fk;
  const Vec3 root(1, 0.9, -2);
  forward_kinematics(t, R.data(), root, fk);
  const auto rest = t.rest_positions();
  for (int j = 0; j < kNumJoints; ++j) {
    const Vec3 want = root + R[0] * (rest[size_t(j)] - rest[0]);
    EXPECT_LT((fk.p_wj[size_t(j)] - want).norm(), 1e-12);
  }
  // the left foot (+x, forward +z at rest) now points along +x
  EXPECT_GT((fk.p_wj[kLFoot] - fk.p_wj[kLAnkle]).x(), 0.1);
}

TEST(Kinematics, ElbowFlexionMovesOnlyTheForearm) {
  const BodyShape& t = template_body();
  std::array<Mat3, kNumJoints> R;
  R.fill(Mat3::Identity());
  R[kLElbow] = axis_rotation(1, -M_PI / 2);  // left forearm (+x) swings forward to +z
  FkFrame fk;
  forward_kinematics(t, R.data(), t.offsets[0], fk);
  const auto rest = t.rest_positions();
  EXPECT_LT((fk.p_wj[kLElbow] - rest[kLElbow]).norm(), 1e-12);
  const Vec3 fore = fk.p_wj[kLWrist] - fk.p_wj[kLElbow];
  EXPECT_NEAR(fore.norm(), t.offsets[kLWrist].norm(), 1e-12);
  EXPECT_GT(fore.z(), 0.25);
}

TEST(Kinematics, RandomPosesKeepBoneLengths) {
  std::mt19937 rng(11);
  const BodyShape& t = template_body();
  const Motion m = test::random_motion(rng, 50, 60, t, 1.2);
  const auto fk = forward_kinematics(m);
  for (const auto& f : fk)
    for (int j = 1; j < kNumJoints; ++j)
      ASSERT_NEAR((f.p_wj[size_t(j)] - f.p_wj[size_t(kParents[size_t(j)])]).norm(),
                  t.offsets[size_t(j)].norm(), 1e-12);
}

TEST(Kinematics, FiniteDifferencesAreExactForPolynomials) {
  Motion m;
  m.fps = 60;
  m.resize(30);
  const Vec3 v0(0.5, 1.0, -0.2), a(0.0, -9.81, 1.0);
  for (int t = 0; t < 30; ++t) {
    const double s = t / 60.0;
    m.root_w[size_t(t)] = v0 * s + 0.5 * a * s * s;
  }
  const auto fk = forward_kinematics(m);
  const auto vel = joint_velocities(fk, 60);
  const auto acc = joint_accelerations(fk, 60);
  for (int t = 1; t < 29; ++t) {
    const double s = t / 60.0;
    for (int j : {0, 7, 20}) {
      ASSERT_LT((vel[size_t(t)][size_t(j)] - (v0 + a * s)).norm(), 1e-9);  // central difference
      ASSERT_LT((acc[size_t(t)][size_t(j)] - a).norm(), 1e-7);
    }
  }
}

}  // namespace
}  // namespace psp::body

namespace psp::body {
namespace {

TEST(Resample, DownsamplingPicksFramesExactly) {
  std::mt19937 rng(12);
  const Motion m = test::random_motion(rng, 241, 120, template_body());
  const Motion r = resample(m, {60.0});
  ASSERT_EQ(r.n_frames(), 121);
  EXPECT_NEAR(r.duration(), m.duration(), 1e-12);
  for (int k = 0; k < r.n_frames(); ++k) {
    for (int j = 0; j < kNumJoints; ++j)
      ASSERT_LT(geodesic_angle(r.frame(k)[j], m.frame(2 * k)[j]), 1e-9);
    ASSERT_LT((r.root_w[size_t(k)] - m.root_w[size_t(2 * k)]).norm(), 1e-12);
  }
}

TEST(Resample, UpsamplingSlerpsRotationsAndKeepsLinearMotion) {
  Motion m;
  m.fps = 30;
  m.resize(31);
  for (int t = 0; t < 31; ++t) {
    for (int j = 0; j < kNumJoints; ++j) m.frame(t)[j] = axis_rotation(j % 3, 0.05 * t);
    m.root_w[size_t(t)] = Vec3(0.1 * t, 0.9, -0.05 * t);  // constant velocity
  }
  const Motion r = resample(m, {60.0});
  ASSERT_EQ(r.n_frames(), 61);
  for (int k = 0; k < r.n_frames(); ++k) {
    const double s = k / 2.0;  // input frame position
    for (int j = 0; j < kNumJoints; ++j)
      ASSERT_LT(geodesic_angle(r.frame(k)[j], axis_rotation(j % 3, 0.05 * s)), 1e-9);
    ASSERT_LT((r.root_w[size_t(k)] - Vec3(0.1 * s, 0.9, -0.05 * s)).norm(), 1e-12);
  }
}

TEST(Resample, SameRateIsIdentity) {
  std::mt19937 rng(13);
  const Motion m = test::random_motion(rng, 20, 60, template_body());
  const Motion r = resample(m, {60.0});
  ASSERT_EQ(r.n_frames(), 20);
  EXPECT_TRUE(r.frame(7)[3].isApprox(m.frame(7)[3]));
}

}  // namespace
}  // namespace psp::body
