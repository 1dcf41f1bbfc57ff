#include <gtest/gtest.h>

#include "body/body_tables.h"
#include "body/kinematics.h"
#include "core/error.h"
#include "io/data_dir.h"
#include "retarget/motion_file.h"
#include "synth/contact_translation.h"
#include "synth/imu_sim.h"
#include "test_util.h"

namespace psp::synth {
namespace {

using namespace body;

std::array<Vec3, kImus> template_sites() { return embedded_tables().template_body.imu_offsets; }

Motion still(int n, const Mat3& root_rot) {
  Motion m;
  m.fps = 60;
  m.shape = template_body();
  m.resize(n);
  for (int t = 0; t < n; ++t) {
    m.frame(t)[0] = root_rot;
    m.root_w[size_t(t)] = m.shape.offsets[0];
  }
  return m;
}

TEST(ImuSim, ConstantVelocityGivesZeroFreeAcceleration) {
  Motion m = still(120, Mat3::Identity());
  for (int t = 0; t < m.n_frames(); ++t) m.root_w[size_t(t)] += Vec3(0.7, -0.1, 1.3) * (t / 60.0);
  const ImuFrames f = simulate_clean(m, template_sites());
  for (int t = 0; t < f.n_frames(); ++t)
    for (int k = 0; k < kImus; ++k)
      ASSERT_LT(f.acc_m[size_t(t)][size_t(k)].norm(), 1e-9) << t << " " << k;
}

TEST(ImuSim, StaticSensorMeasuresPlusGInAnyOrientation) {
  std::mt19937 rng(8);
  for (int i = 0; i < 20; ++i) {
    const Mat3 R = test::random_rotation(rng);
    const ImuFrames f = simulate_clean(still(20, R), template_sites());
    for (int k = 0; k < kImus; ++k) {
      const Mat3& R_ms = f.R_mb[10][size_t(k)];
      const Vec3 sf = specific_force_s(R_ms, f.acc_m[10][size_t(k)]);
      ASSERT_NEAR(sf.norm(), 9.81, 1e-9);
      ASSERT_LT((R_ms * sf - Vec3(0, 9.81, 0)).norm(), 1e-9);  // up, in the world
    }
  }
}

TEST(ImuSim, SpinningSensorReportsItsRate) {
  Motion m = still(240, Mat3::Identity());
  const Vec3 w(0.3, 1.2, -0.5);  // rad/s
  for (int t = 0; t < m.n_frames(); ++t) m.frame(t)[0] = so3_exp(w * (t / 60.0));
  const ImuFrames f = simulate_clean(m, template_sites());
  for (int t = 0; t < f.n_frames(); ++t)
    for (int k = 0; k < kImus; ++k) ASSERT_LT((f.gyro_m[size_t(t)][size_t(k)] - w).norm(), 1e-9);
  // the pelvis sensor sits on the rotation axis' joint: it only feels the centripetal term
  EXPECT_LT(f.acc_m[120][5].norm(), 1.0);
}

TEST(ImuSim, RealisticIsDeterministicNoisyAndCalibrated) {
  std::mt19937 rng(9);
  const Motion m = test::random_motion(rng, 600, 60, template_body(), 0.5);
  const ImuFrames clean = simulate_clean(m, template_sites());
  long resets = 0;
  const ImuFrames a = simulate_realistic(m, template_sites(), 42, {}, {}, {}, &resets);
  const ImuFrames b = simulate_realistic(m, template_sites(), 42);
  const ImuFrames c = simulate_realistic(m, template_sites(), 43);
  EXPECT_EQ(resets, 0);
  double diff_ab = 0, diff_ac = 0, ang = 0, ang_sum = 0, acc_err = 0;
  for (int t = 60; t < m.n_frames(); ++t)
    for (int k = 0; k < kImus; ++k) {
      diff_ab += (a.acc_m[size_t(t)][size_t(k)] - b.acc_m[size_t(t)][size_t(k)]).norm();
      diff_ac += (a.acc_m[size_t(t)][size_t(k)] - c.acc_m[size_t(t)][size_t(k)]).norm();
      const double e =
          geodesic_angle(a.R_mb[size_t(t)][size_t(k)], clean.R_mb[size_t(t)][size_t(k)]);
      ang = std::max(ang, e);
      ang_sum += e;
      acc_err += (a.acc_m[size_t(t)][size_t(k)] - clean.acc_m[size_t(t)][size_t(k)]).norm();
    }
  EXPECT_EQ(diff_ab, 0.0);  // same seed, same signals
  EXPECT_GT(diff_ac, 0.0);
  EXPECT_GT(acc_err, 0.0);
  // calibration error (~6 deg, digest 3.3) + random walk + filter during brisk random motion
  EXPECT_LT(ang_sum / (540 * kImus) * 180 / M_PI, 12.0);
  EXPECT_LT(ang * 180 / M_PI, 30.0);
  EXPECT_LT(acc_err / (540 * kImus), 1.5);  // m/s^2 on average
}

// a squat with the feet planted on the template, replayed on a 0.6x body
TEST(ContactTranslation, PlantedFeetStayPlantedOnASmallBody) {
  const BodyShape& tb = template_body();
  Motion gt;
  gt.fps = 60;
  gt.shape = tb;
  gt.resize(240);
  FkFrame fk;
  for (int t = 0; t < 240; ++t) {
    const double bend = 0.6 * (1 - std::cos(2 * M_PI * t / 120.0));
    Mat3* R = gt.frame(t);
    R[kLHip] = R[kRHip] = axis_rotation(0, -bend);
    R[kLKnee] = R[kRKnee] = axis_rotation(0, 2 * bend);
    R[kLAnkle] = R[kRAnkle] = axis_rotation(0, -bend);
    forward_kinematics(tb, R, Vec3::Zero(), fk);
    const auto feet = foot_points_w(tb, fk);
    gt.root_w[size_t(t)] =
        Vec3(0.1, -feet[0].y(), 0.3) - Vec3(feet[0].x(), 0, feet[0].z());  // left heel fixed
  }
  const BodyShape small = scale_to_height(tb, 0.6 * tb.height);
  ContactTranslation info;
  const Motion out = replay_on_body(gt, small, {}, &info);
  double slip = 0, lowest = 1e9;
  Vec3 start = Vec3::Zero();
  for (int t = 0; t < out.n_frames(); ++t) {
    forward_kinematics(small, out.frame(t), out.root_w[size_t(t)], fk);
    const auto p = foot_points_w(small, fk);
    for (const Vec3& q : p) lowest = std::min(lowest, q.y());
    if (t == 0) start = p[0];
    slip = std::max(slip, Vec3(p[0] - start).cwiseProduct(Vec3(1, 0, 1)).norm());
    ASSERT_TRUE(info.contact[size_t(t)][0]);
  }
  EXPECT_LT(slip, 1e-9);
  EXPECT_GT(lowest, -1e-9);
}

TEST(ContactTranslation, WalkingOnASmallBodyKeepsStanceFeetStill) {
  std::string data;
  try {
    data = io::resolve_data_dir();
  } catch (const Error&) {
    GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped";
  }
  std::string walk;
  try {
    walk = io::unpack_archive(data + "/mocap/bandai-namco-1.tar.xz") +
           "/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_walk_normal_001.bvh";
  } catch (const Error& e) {
    GTEST_SKIP() << e.what();
  }
  const Motion gt = retarget::load_motion(walk);
  const BodyShape small = scale_to_height(template_body(), 0.6 * template_body().height);
  ContactTranslation info;
  const Motion out = replay_on_body(gt, small, {}, &info);
  FkFrame fk;
  std::array<Vec3, 4> start{};
  double worst = 0, lowest = 1e9;
  int phases = 0;
  for (int t = 0; t < out.n_frames(); ++t) {
    forward_kinematics(small, out.frame(t), out.root_w[size_t(t)], fk);
    const auto p = foot_points_w(small, fk);
    for (int k = 0; k < 4; ++k) {
      lowest = std::min(lowest, p[size_t(k)].y());
      const bool c = info.contact[size_t(t)][size_t(k)];
      const bool began = c && (t == 0 || !info.contact[size_t(t - 1)][size_t(k)]);
      if (began) {
        start[size_t(k)] = p[size_t(k)];
        ++phases;
      }
      if (c)
        worst = std::max(worst,
                         Vec3(p[size_t(k)] - start[size_t(k)]).cwiseProduct(Vec3(1, 0, 1)).norm());
    }
  }
  std::printf(
      "[ data ] walk on a 0.6x body: %d contact phases, worst stance slip %.2f cm, lowest point "
      "%.2f cm\n",
      phases, 100 * worst, 100 * lowest);
  EXPECT_GT(phases, 8);
  EXPECT_LE(worst, 0.01);
  EXPECT_GT(lowest, -1e-9);
}

}  // namespace
}  // namespace psp::synth
