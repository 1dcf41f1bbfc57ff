// The analysis outputs (body/joint_angles.h): clinical angles with known rotations, and a walk
// whose hips and knees are known (tests/gait_fixture.h).
#include "body/joint_angles.h"

#include <gtest/gtest.h>

#include <cmath>

#include "gait_fixture.h"

namespace psp::body {
namespace {

constexpr double kDeg = M_PI / 180;

TEST(JointAngles, FlexionAndHeadingOfKnownRotations) {
  EXPECT_NEAR(hip_flexion_deg(axis_rotation(0, -30 * kDeg)), 30, 1e-9);  // thigh forward
  EXPECT_NEAR(hip_flexion_deg(axis_rotation(0, 15 * kDeg)), -15, 1e-9);  // extension
  EXPECT_NEAR(knee_flexion_deg(axis_rotation(0, 40 * kDeg)), 40, 1e-9);  // shank back
  EXPECT_NEAR(knee_flexion_deg(Mat3::Identity()), 0, 1e-12);
  // abduction and twist do not read as flexion
  EXPECT_NEAR(knee_flexion_deg(axis_rotation(1, 0.8)), 0, 1e-9);
  EXPECT_NEAR(hip_flexion_deg(axis_rotation(2, 0.3)), 0, 1e-9);
  EXPECT_NEAR(heading_deg(axis_rotation(1, 50 * kDeg)), 50, 1e-9);
  EXPECT_NEAR(heading_deg(axis_rotation(1, -170 * kDeg)), -170, 1e-9);
}

TEST(JointAngles, AWalkHasItsHipsKneesHeightAndHeading) {
  test::GaitParams g;
  g.heading = 0.6;
  const Motion m = test::npose_then_walk(g);
  const MotionAnalysis a = analyse_motion(m);
  ASSERT_EQ(int(a.joints_w.size()), m.n_frames());
  double knee_max = -1e9, hip_min = 1e9, hip_max = -1e9;
  for (size_t t = 3 * 60; t < 6 * 60; ++t)  // the walk at full amplitude
    for (int s = 0; s < 2; ++s) {
      knee_max = std::max(knee_max, a.knee_flexion_deg[t][size_t(s)]);
      hip_min = std::min(hip_min, a.hip_flexion_deg[t][size_t(s)]);
      hip_max = std::max(hip_max, a.hip_flexion_deg[t][size_t(s)]);
    }
  EXPECT_NEAR(knee_max, 60, 0.5);  // 5 + 55 deg in mid-swing
  EXPECT_NEAR(hip_min, -10, 0.5);
  EXPECT_NEAR(hip_max, 20, 0.5);
  EXPECT_NEAR(a.knee_flexion_deg[30][0], 0, 1e-9);         // standing
  EXPECT_NEAR(a.pelvis_heading_deg[30], 0.6 / kDeg, 0.5);  // standing (0.4 deg sway)
  EXPECT_NEAR(a.pelvis_height_m[30], m.shape.offsets[0].y(), 1e-9);
  EXPECT_LT((a.joints_w[100][kPelvis] - m.root_w[100]).norm(), 1e-12);
  // standing: the ankles straight below the hips, the floor under the feet
  const Vec3 leg = a.joints_w[30][kLAnkle] - a.joints_w[30][kLHip];
  EXPECT_LT(std::hypot(leg.x(), leg.z()), 0.03);
  EXPECT_LT(a.joints_w[30][kLAnkle].y(), 0.15);
}

}  // namespace
}  // namespace psp::body
