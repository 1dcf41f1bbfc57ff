// Augmentation before synthesis: mirroring (joints, root path and the simulated sensors swap and
// reflect), playback speed (the same poses at scaled times) and heading.
#include "synth/augment.h"

#include <gtest/gtest.h>

#include "body/kinematics.h"
#include "core/error.h"
#include "pipeline/mirror.h"
#include "synth/imu_sim.h"
#include "test_util.h"

namespace psp::synth {
namespace {

using namespace body;

const Mat3 kS = Vec3(-1, 1, 1).asDiagonal();

// the template made exactly left-right symmetric (right side = the left reflected)
BodyShape symmetric_body() {
  BodyShape b = template_body();
  for (int j = 0; j < kNumJoints; ++j) {
    const int m = mirror_joint(j);
    if (m == j)
      b.offsets[size_t(j)].x() = 0;
    else if (kJointNames[size_t(j)][0] == 'R')
      b.offsets[size_t(j)] = kS * b.offsets[size_t(m)];
  }
  b.feet[1].heel_j = kS * b.feet[0].heel_j;
  b.feet[1].toe_j = kS * b.feet[0].toe_j;
  return b;
}

// sites: left forearm, right forearm, left shank, right shank, head, pelvis (offsets in joint
// frames)
std::array<Vec3, kImus> symmetric_sites() {
  return {Vec3(0.2, 0.0, -0.03),   Vec3(-0.2, 0.0, -0.03), Vec3(0.01, -0.1, 0.05),
          Vec3(-0.01, -0.1, 0.05), Vec3(0, 0.1, 0.08),     Vec3(0, 0.05, -0.1)};
}

TEST(Augment, MirroringARaisedLeftArmRaisesTheRightArm) {
  Motion m;
  m.shape = symmetric_body();
  m.resize(60);
  for (int t = 0; t < 60; ++t) {
    m.root_w[size_t(t)] =
        m.shape.offsets[0] + Vec3(0.4, 0, 0.1) * (t / 60.0);    // walking to the left
    m.frame(t)[kLShoulder] = axis_rotation(2, 1.4 * t / 59.0);  // left arm up to 80 deg
    m.frame(t)[kLKnee] = axis_rotation(0, 0.5);                 // left knee bent
  }
  const Motion mm = mirror_motion(m);
  FkFrame a, b;
  forward_kinematics(m.shape, m.frame(59), m.root_w[59], a);
  forward_kinematics(mm.shape, mm.frame(59), mm.root_w[59], b);
  EXPECT_GT(a.p_wj[kLWrist].y() - a.p_wj[kLShoulder].y(), 0.4);
  EXPECT_GT(b.p_wj[kRWrist].y() - b.p_wj[kRShoulder].y(), 0.4);  // now the right arm is up
  EXPECT_LT(std::abs(b.p_wj[kLWrist].y() - b.p_wj[kLShoulder].y()), 1e-9);
  EXPECT_LT(mm.root_w[59].x(), 0);  // and walking to the right
  for (int j = 0; j < kNumJoints; ++j)
    EXPECT_LT((b.p_wj[size_t(j)] - kS * a.p_wj[size_t(mirror_joint(j))]).norm(), 1e-12)
        << kJointNames[size_t(j)];
  EXPECT_GT(geodesic_angle(mm.frame(30)[kRKnee], Mat3::Identity()), 0.49);
  EXPECT_LT(geodesic_angle(mm.frame(30)[kLKnee], Mat3::Identity()), 1e-12);
}

TEST(Augment, MirroredSensorsAreTheOtherSideReflected) {
  std::mt19937 rng(71);
  const Motion m = test::random_motion(rng, 180, 60, symmetric_body(), 0.7);
  const Motion mm = mirror_motion(m);
  const ImuFrames f = simulate_clean(m, symmetric_sites()),
                  g = simulate_clean(mm, symmetric_sites());
  const int swap[kImus] = {1, 0, 3, 2, 4, 5};
  for (int t = 0; t < f.n_frames(); ++t)
    for (int k = 0; k < kImus; ++k) {
      const int o = swap[k];
      ASSERT_LT((g.R_mb[size_t(t)][size_t(k)] - kS * f.R_mb[size_t(t)][size_t(o)] * kS).norm(),
                1e-9);
      ASSERT_LT((g.acc_m[size_t(t)][size_t(k)] - kS * f.acc_m[size_t(t)][size_t(o)]).norm(), 1e-7);
      // angular velocity is a pseudovector: a reflection flips it once more
      ASSERT_LT((g.gyro_m[size_t(t)][size_t(k)] + kS * f.gyro_m[size_t(t)][size_t(o)]).norm(),
                1e-7);
    }
  // the tracker's test-time mirroring (pipeline/mirror.h) maps a frame to the mirrored synthesis'
  for (int t = 0; t < f.n_frames(); t += 7) {
    ImuFrame a, b;
    for (int k = 0; k < kImus; ++k) {
      a.R_mb[size_t(k)] = f.R_mb[size_t(t)][size_t(k)];
      a.acc_m[size_t(k)] = f.acc_m[size_t(t)][size_t(k)];
      a.gyro_m[size_t(k)] = f.gyro_m[size_t(t)][size_t(k)];
    }
    pipeline::mirror_frame(a, b);
    for (int k = 0; k < kImus; ++k) {
      ASSERT_LT((b.R_mb[size_t(k)] - g.R_mb[size_t(t)][size_t(k)]).norm(), 1e-9) << t << " " << k;
      ASSERT_LT((b.acc_m[size_t(k)] - g.acc_m[size_t(t)][size_t(k)]).norm(), 1e-7);
      ASSERT_LT((b.gyro_m[size_t(k)] - g.gyro_m[size_t(t)][size_t(k)]).norm(), 1e-7);
    }
  }
  const Motion back = mirror_motion(mm);
  for (size_t i = 0; i < m.R_local.size(); ++i)
    ASSERT_LT((back.R_local[i] - m.R_local[i]).norm(), 1e-15);
}

TEST(Augment, SpeedPlaysTheSamePosesFaster) {
  std::mt19937 rng(72);
  const Motion m = test::random_motion(rng, 241, 60, template_body(), 0.5);
  const Motion fast = change_speed(m, 1.25);
  EXPECT_DOUBLE_EQ(fast.fps, 60);
  EXPECT_NEAR(fast.duration(), m.duration() / 1.25, 1.0 / 60);
  for (int k = 0; 5 * k < m.n_frames() && 4 * k < fast.n_frames();
       ++k)  // t = 4k/60 s fast = 5k/60 s slow
    for (int j = 0; j < kNumJoints; ++j)
      ASSERT_LT(geodesic_angle(fast.frame(4 * k)[j], m.frame(5 * k)[j]), 1e-9) << k << " " << j;
  const Motion slow = change_speed(m, 0.8);
  EXPECT_NEAR(slow.duration(), m.duration() / 0.8, 1.0 / 60);
  EXPECT_THROW(change_speed(m, 0), Error);
}

TEST(Augment, HeadingTurnsTheRootOnly) {
  std::mt19937 rng(73);
  const Motion m = test::random_motion(rng, 30, 60, template_body(), 0.5);
  const Motion h = turn_heading(m, M_PI / 2);
  EXPECT_LT((h.root_w[10] - Vec3(m.root_w[10].z(), m.root_w[10].y(), -m.root_w[10].x())).norm(),
            1e-12);
  EXPECT_LT((h.frame(10)[5] - m.frame(10)[5]).norm(), 1e-15);
  AugmentDraw d;
  d.speed_min = 0.8;
  d.speed_max = 1.25;
  d.random_heading = true;
  const AugmentParams p = draw_augment(d, 5, true), q = draw_augment(d, 5, true);
  EXPECT_EQ(p.speed, q.speed);  // deterministic for a seed
  EXPECT_GE(p.speed, 0.8);
  EXPECT_LE(p.speed, 1.25);
  EXPECT_NE(draw_augment(d, 6, false).yaw, p.yaw);
}

// the template scaled by k about the floor (every offset and foot point)
BodyShape scaled_template(double k) {
  BodyShape b = template_body();
  for (auto& o : b.offsets) o *= k;
  for (auto& f : b.feet) f.heel_j *= k, f.toe_j *= k;
  b.head_top *= k;
  b.height *= k;
  return b;
}

TEST(Augment, FroudeTempoIsTheSquareRootOfTheLegRatioOnTopOfTheDrawnSpeed) {
  EXPECT_NEAR(froude_speed(template_body()), 1.0, 1e-12);
  EXPECT_NEAR(froude_speed(scaled_template(0.64)), 1.25, 1e-12);  // a child steps faster
  EXPECT_NEAR(froude_speed(scaled_template(1.21)), 1 / 1.1, 1e-12);
  AugmentDraw d;
  d.speed_min = 0.8;
  d.speed_max = 1.25;
  const double drawn = draw_augment(d, 9, false).speed;
  d.froude = true;
  EXPECT_EQ(draw_augment(d, 9, false).speed, drawn);  // the template keeps the drawn speed
  EXPECT_NEAR(draw_augment(d, 9, false, scaled_template(0.64)).speed, drawn * 1.25, 1e-12);
  EXPECT_EQ(draw_augment(d, 9, false, scaled_template(0.01)).speed, 4.0);  // clamped
  BodyShape flat = template_body();
  flat.offsets[0].y() = 0;
  EXPECT_THROW(froude_speed(flat), Error);
}

}  // namespace
}  // namespace psp::synth
