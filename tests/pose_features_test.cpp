// Network inputs / targets (digest 1.2, 1.4, 1.5), pose assembly and the pose metrics (digest 4.1).
#include "nn/pose_features.h"

#include <gtest/gtest.h>

#include <random>

#include "body/body_tables.h"
#include "body/kinematics.h"
#include "core/biquad.h"
#include "eval/pose_metrics.h"
#include "eval/translation_metrics.h"
#include "io/npz.h"
#include "synth/dataset.h"
#include "template_clip.h"
#include "test_util.h"
#include "train/sequences.h"

namespace psp {
namespace {

using body::kNumJoints;

std::array<Mat3, kNumJoints> random_pose(std::mt19937& rng, double amp) {
  std::normal_distribution<double> n(0, amp);
  std::array<Mat3, kNumJoints> R;
  for (auto& r : R) r = so3_exp(Vec3(n(rng), n(rng), n(rng)));
  return R;
}

using test::template_clip;

TEST(PoseFeatures, AssemblyInvertsTheReducedRotations) {
  std::mt19937 rng(3);
  std::array<Mat3, kNumJoints> R = random_pose(rng, 0.5);
  for (int j : nn::kIgnoredJoints)
    if (j) R[size_t(j)] = Mat3::Identity();  // what the networks cannot observe
  float r90[90];
  nn::reduced_r6d(R, r90);
  std::array<Mat3, kNumJoints> back;
  nn::assemble_pose(r90, R[0], back.data());
  for (int j = 0; j < kNumJoints; ++j)
    EXPECT_LT((back[size_t(j)] - R[size_t(j)]).norm(), 1e-5) << j;
}

TEST(PoseFeatures, PipInputIsRootRelative) {
  ImuFrame f;
  std::mt19937 rng(4);
  for (int i = 0; i < 6; ++i) {
    f.R_mb[size_t(i)] = so3_exp(Vec3::Random());
    f.acc_m[size_t(i)] = Vec3::Random() * 5;
    f.gyro_m[size_t(i)].setZero();
  }
  float x[72];
  nn::pip_imu_input(f, x);
  const Mat3 Rt = f.R_mb[5].transpose();
  const Vec3 a0 = Rt * (f.acc_m[0] - f.acc_m[5]), a5 = Rt * f.acc_m[5];
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(x[k], a0[k], 1e-5);
    EXPECT_NEAR(x[15 + k], a5[k], 1e-5);
  }
  const Mat3 R1 = Rt * f.R_mb[1];
  EXPECT_NEAR(x[18 + 9 + 5], R1(1, 2), 1e-6);          // leaf: relative to the root, row-major
  EXPECT_NEAR(x[18 + 45 + 1], f.R_mb[5](0, 1), 1e-6);  // root: global
}

// A body spinning about the vertical at 2 rad/s with a fixed pose: the leaf sites do not move in
// the root frame, so the whole measured relative acceleration is centripetal, -w^2 r_perp, and the
// fictitious-acceleration target must be exactly that (digest 1.5 [derived]).
TEST(PoseFeatures, FictitiousTargetOfASpinIsCentripetal) {
  body::Motion m;
  m.fps = 60;
  m.resize(120);
  const double w = 2.0;
  for (int t = 0; t < 120; ++t) {
    m.frame(t)[0] = axis_rotation(1, w * t / 60.0);
    m.root_w[size_t(t)] = Vec3(0, 1.5, 0);
  }
  const synth::SynthClip clip = template_clip(m, "spin");
  const nn::Sequence s = train::make_sequence(nn::SubNet::pnp_fict, clip);
  ASSERT_EQ(s.frames, 120);
  double worst = 0;
  for (int t = 10; t < 110; ++t) {
    const float* p = &s.x[size_t(t) * 108 + 93];  // previous p_rb (constant here)
    const float* f = &s.y[size_t(t) * 15];
    for (int i = 0; i < 5; ++i) {
      const Vec3 r(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      const Vec3 expect = -w * w * Vec3(r.x(), 0, r.z());
      const Vec3 got = Vec3(f[3 * i], f[3 * i + 1], f[3 * i + 2]) * nn::kPnpFictScale;
      worst = std::max(worst, (got - expect).norm() / std::max(0.1, expect.norm()));
    }
    EXPECT_NEAR(s.x[size_t(t) * 108 + 73], w / nn::kPnpGyroScale, 1e-3);  // w_rr (y) / 4
  }
  EXPECT_LT(worst, 0.01);
}

// psp train --net kin --kin-band: the same inputs; every target channel is the full-band target
// through the shape estimate's band (causal, from the clip's start), with no rescaling. And
// --kin-ratios: the same inputs with the six relative sizes after them, the same targets.
TEST(PoseFeatures, BandPassedKinTargetsAreTheFullBandOnesFiltered) {
  body::Motion m;
  m.fps = 60;
  m.resize(240);
  for (int t = 0; t < 240; ++t) {  // a body swaying about the vertical at 0.6 Hz, arms bending
    const double s = std::sin(2 * M_PI * 0.6 * t / 60.0);
    m.frame(t)[0] = axis_rotation(1, 0.8 * s);
    m.frame(t)[18] = axis_rotation(1, 0.5 + 0.4 * s);  // L_Elbow
    m.root_w[size_t(t)] = Vec3(0.1 * s, 1.0, 0);
  }
  const synth::SynthClip clip = template_clip(m, "sway");
  train::SequenceOptions o;
  o.kin_band_hz = {0.3, 1.0};
  const nn::Sequence full = train::make_sequence(nn::SubNet::kin, clip);
  const nn::Sequence band = train::make_sequence(nn::SubNet::kin, clip, o);
  ASSERT_EQ(band.frames, 240);
  EXPECT_EQ(band.x, full.x);
  ASSERT_EQ(band.y.size(), full.y.size());
  const BandPass q = band_pass(0.3, 1.0, 60);
  std::array<BandPassState, 15> st{};
  double energy = 0;
  for (int t = 0; t < 240; ++t)
    for (int k = 0; k < 15; ++k) {
      const size_t i = size_t(t) * 15 + size_t(k);
      const double want = band_step(q, st[size_t(k)], double(full.y[i]));
      EXPECT_NEAR(band.y[i], want, 1e-6) << "frame " << t << " channel " << k;
      energy += want * want;
    }
  EXPECT_GT(energy, 1e-3);  // the sway is in the band: the check compares a real signal

  // psp train --kin-ratios: every frame's 90 inputs and then the six relative sizes, which vary
  train::SequenceOptions r;
  r.kin_ratios = true;
  const nn::Sequence wide = train::make_sequence(nn::SubNet::kin, clip, r);
  ASSERT_EQ(wide.x.size(), size_t(240 * nn::kKinInputsRatios));
  EXPECT_EQ(wide.y, full.y);
  double spread = 0;
  for (int t = 0; t < 240; ++t) {
    const float* w = &wide.x[size_t(t * nn::kKinInputsRatios)];
    for (int k = 0; k < nn::kKinInputs; ++k)
      ASSERT_EQ(w[k], full.x[size_t(t * nn::kKinInputs + k)]) << "frame " << t << " input " << k;
    for (int i = 0; i < kImus; ++i)
      spread = std::max(spread, std::abs(double(w[nn::kKinInputs + i])));
  }
  EXPECT_GT(spread, 0.3);
}

// psp train --gaps: a lost sensor as psp live feeds it, inside its gap only; targets untouched
TEST(SensorGaps, ALostSiteIsStillAndSilentInsideItsGapOnly) {
  body::Motion m;
  m.fps = 60;
  m.resize(240);
  for (int t = 0; t < 240; ++t) {  // arms, legs and head swinging: every site moves
    const double s = std::sin(2 * M_PI * 1.0 * t / 60.0);
    for (int j : {1, 2, 4, 5, 15, 16, 17, 18, 19})
      m.frame(t)[size_t(j)] = axis_rotation(0, 0.4 * s);
    m.root_w[size_t(t)] = Vec3(0, 1.0, 0.5 * t / 60.0);
  }
  const synth::SynthClip clip = template_clip(m, "swing");
  train::SequenceOptions o;
  o.gap_fraction = 1;
  const train::SensorGap g = train::sensor_gap(clip, o);
  ASSERT_GT(g.frames, 0);
  EXPECT_NE(g.site, kRootImu);
  EXPECT_EQ(train::sensor_gap(clip, o).first, g.first);  // the same every epoch
  const nn::Sequence clean = train::make_sequence(nn::SubNet::ra, clip);
  const nn::Sequence gapped = train::make_sequence(nn::SubNet::ra, clip, o);
  EXPECT_EQ(gapped.y, clean.y);
  const int in = int(clean.x.size()) / clean.frames;
  int zero = 0, changed_outside = 0;
  for (int t = 0; t < clean.frames; ++t)
    for (int k = 0; k < in; ++k) {
      const size_t i = size_t(t * in + k);
      const bool inside = t >= g.first && t < g.first + g.frames && k / 3 == g.site && k < 18;
      if (inside)
        zero += gapped.x[i] == 0.0f && clean.x[i] != 0.0f;
      else
        changed_outside += gapped.x[i] != clean.x[i];
    }
  EXPECT_GT(zero, g.frames);      // the site's acceleration is gone ...
  EXPECT_EQ(changed_outside, 0);  // ... and nothing else changed
  const nn::Sequence vel = train::make_sequence(nn::SubNet::pnp_vel, clip, o);
  EXPECT_EQ(vel.y, train::make_sequence(nn::SubNet::pnp_vel, clip).y);
  o.gap_fraction = 0;
  EXPECT_EQ(train::sensor_gap(clip, o).frames, 0);
  EXPECT_EQ(train::make_sequence(nn::SubNet::ra, clip, o).x, clean.x);
}

TEST(SensorGaps, TheFractionLengthsAndSitesAreAsAsked) {
  train::SequenceOptions o;
  o.gap_fraction = 0.3;
  synth::SynthClip c;
  c.frames = 600;
  c.fps = 60;
  int with = 0;
  std::array<int, kImus> sites{};
  for (int k = 0; k < 2000; ++k) {
    c.path = "clip_" + std::to_string(k) + ".npz";
    const train::SensorGap g = train::sensor_gap(c, o);
    if (!g.frames) continue;
    ++with;
    ++sites[size_t(g.site)];
    synth::SynthClip moved = c;  // the same clip in another folder: the same gap
    moved.path = "/elsewhere/train/" + c.path;
    EXPECT_EQ(train::sensor_gap(moved, o).first, g.first);
    EXPECT_GE(g.frames, 18);
    EXPECT_LE(g.frames, 90);
    EXPECT_GE(g.first, 1);
    EXPECT_LE(g.first + g.frames, c.frames - 1);
  }
  EXPECT_NEAR(with / 2000.0, 0.3, 0.04);
  EXPECT_EQ(sites[kRootImu], 0);
  for (int i = 0; i < 5; ++i) EXPECT_GT(sites[size_t(i)], with / 10) << "site " << i;
}

TEST(SensorHolds, AMissingSampleIsHeldAsTheLiveAssemblerHoldsIt) {
  body::Motion m;
  m.fps = 60;
  m.resize(600);
  for (int t = 0; t < 600; ++t) {  // every site turning
    const double s = std::sin(2 * M_PI * 0.7 * t / 60.0);
    for (int j : {1, 2, 4, 5, 15, 16, 17, 18, 19})
      m.frame(t)[size_t(j)] = axis_rotation(0, 0.5 * s);
    m.root_w[size_t(t)] = Vec3(0, 1.0, 0.5 * t / 60.0);
  }
  const synth::SynthClip clip = template_clip(m, "turning");
  train::SequenceOptions o;
  o.hold_rate = 0.05;
  const std::vector<ImuFrame> in = train::live_inputs(clip, o);
  ASSERT_EQ(in.size(), clip.tgt_imu.size());
  EXPECT_EQ(train::live_inputs(clip, o)[300].acc_m[2], in[300].acc_m[2]);  // the same every epoch
  long held = 0, fresh = 0;
  for (size_t t = 1; t < in.size(); ++t)
    for (size_t i = 0; i < size_t(kRootImu); ++i) {  // the pelvis glides: a hold looks fresh
      const ImuFrame &f = in[t], &truth = clip.tgt_imu[t], &last = in[t - 1];
      if (f.acc_m[i] == truth.acc_m[i] && f.R_mb[i] == truth.R_mb[i]) {
        ++fresh;
        continue;
      }
      ++held;  // the last acceleration and angular velocity, the orientation turned on with it
      EXPECT_EQ(f.acc_m[i], last.acc_m[i]);
      EXPECT_EQ(f.gyro_m[i], last.gyro_m[i]);
      EXPECT_LT((f.R_mb[i] - so3_exp(last.gyro_m[i] / 60.0) * last.R_mb[i]).norm(), 1e-12);
    }
  EXPECT_NEAR(double(held) / double(held + fresh), 0.05, 0.01);
  o.hold_rate = 0;
  const std::vector<ImuFrame> none = train::live_inputs(clip, o);
  for (size_t t = 0; t < in.size(); ++t) EXPECT_EQ(none[t].acc_m[3], clip.tgt_imu[t].acc_m[3]);
  // the held inputs reach the sequence; the targets stay the truth
  o.hold_rate = 0.05;
  const nn::Sequence a = train::make_sequence(nn::SubNet::pnp_leaf, clip),
                     b = train::make_sequence(nn::SubNet::pnp_leaf, clip, o);
  EXPECT_EQ(a.y, b.y);
  EXPECT_NE(a.x, b.x);
}

TEST(PoseMetrics, ZeroForIdenticalAndExactForAKnownHipError) {
  std::mt19937 rng(5);
  std::vector<eval::Pose> gt;
  for (int t = 0; t < 10; ++t) gt.push_back(random_pose(rng, 0.3));
  const auto same = eval::pose_errors(body::template_body(), gt, gt, 60);
  EXPECT_NEAR(same.sip_deg, 0, 1e-9);
  EXPECT_NEAR(same.joint_cm, 0, 1e-9);
  std::vector<eval::Pose> pred = gt;
  for (auto& p : pred) {
    p[1] = p[1] * axis_rotation(0, 10 * M_PI / 180);  // the left hip 10 degrees off
    p[0] = so3_exp(Vec3(1, 2, 3));                    // the root is ignored (digest 4.1)
  }
  const auto e = eval::pose_errors(body::template_body(), pred, gt, 60);
  EXPECT_NEAR(e.sip_deg, 10.0 / 4, 1e-6);         // one of the four SIP joints
  EXPECT_NEAR(e.angle_deg, 4 * 10.0 / 24, 1e-6);  // hip, knee, ankle, foot inherit it
  EXPECT_GT(e.joint_cm, 0.5);
  EXPECT_GT(e.jitter_kms3, 0);
  std::vector<eval::Pose> still(10, gt[0]);
  EXPECT_NEAR(eval::pose_errors(body::template_body(), still, still, 60).jitter_kms3, 0, 1e-9);
  const auto m = eval::mean_errors({same, e});
  EXPECT_NEAR(m.sip_deg, 10.0 / 8, 1e-6);
  EXPECT_EQ(m.frames, 20);
}

}  // namespace
}  // namespace psp

namespace psp {
namespace {

TEST(TranslationMetrics, HalfSpeedLosesHalfOfEveryMetre) {
  std::vector<Vec3> gt, half;
  for (int t = 0; t < 600; ++t) {  // 10 s at 1.2 m/s in a straight line: 12 m
    gt.push_back(Vec3(0, 1, 1.2 * t / 60.0));
    half.push_back(Vec3(0, 1, 0.6 * t / 60.0));
  }
  const eval::TranslationErrors e = eval::translation_errors(half, gt);
  EXPECT_NEAR(e.travelled_m, 1.2 * 599 / 60, 1e-9);
  EXPECT_NEAR(e.per_metre, 0.5, 1e-9);
  for (int w = 1; w <= 7; ++w) {
    EXPECT_GT(e.pairs[size_t(w - 1)], 0);
    EXPECT_NEAR(e.error_m[size_t(w - 1)], 0.5 * w, 1e-9) << w;
  }
  const eval::TranslationErrors same = eval::translation_errors(gt, gt);
  EXPECT_NEAR(same.per_metre, 0, 1e-12);
  std::vector<Vec3> still(100, Vec3::Zero());  // no travel: no pairs, no error
  EXPECT_EQ(eval::translation_errors(still, still).pairs[0], 0);
  EXPECT_NEAR(eval::mean_translation({e, same}).per_metre, 0.25, 1e-9);
  EXPECT_NEAR(e.along_per_metre, -0.5, 1e-9);  // all of it a shrunk speed
  EXPECT_NEAR(e.across_per_metre, 0, 1e-9);
}

// The error of a path turned by 30 degrees at the true speed is mostly across it; back and forth
// on the spot has no direction to split along
TEST(TranslationMetrics, ATurnedPathErrsAcrossAShortOneAlong) {
  std::vector<Vec3> gt, turned, longer, pace, pace_pred;
  const double a = M_PI / 6;
  for (int t = 0; t < 600; ++t) {
    const double s = 1.2 * t / 60.0;
    gt.push_back(Vec3(0, 1, s));
    turned.push_back(Vec3(s * std::sin(a), 1, s * std::cos(a)));
    longer.push_back(Vec3(0, 1, 1.5 * s));
    pace.push_back(Vec3(0, 1, 0.02 * std::sin(t / 3.0)));  // 4 cm back and forth, 2.5 m
    pace_pred.push_back(Vec3(0, 1, 0));
  }
  const eval::TranslationErrors e = eval::translation_errors(turned, gt);
  EXPECT_NEAR(e.across_per_metre, std::sin(a), 1e-9);
  EXPECT_NEAR(e.along_per_metre, std::cos(a) - 1, 1e-9);
  EXPECT_NEAR(eval::translation_errors(longer, gt).along_per_metre, 0.5, 1e-9);
  const eval::TranslationErrors p = eval::translation_errors(pace_pred, pace);
  EXPECT_GT(p.per_metre, 0.0);
  EXPECT_EQ(p.along_per_metre, 0.0);
}

}  // namespace
}  // namespace psp

namespace psp {
namespace {

// a toy skinned body: one vertex 10 cm below each joint, fully weighted to it
TEST(PoseMetrics, VertexErrorFollowsTheSkinnedMesh) {
  body::BodyModel b;
  b.shape = body::template_body();
  body::FkFrame fk;
  std::array<Mat3, body::kNumJoints> rest;
  rest.fill(Mat3::Identity());
  body::forward_kinematics(b.shape, rest.data(), b.shape.offsets[0], fk);
  for (int j = 0; j < body::kNumJoints; ++j) {
    b.mesh.rest.push_back(fk.p_wj[size_t(j)] - Vec3(0, 0.1, 0));
    b.mesh.skin.joint.push_back({j, 0, 0, 0});
    b.mesh.skin.weight.push_back({1, 0, 0, 0});
  }
  std::vector<eval::Pose> gt(3, rest), pred = gt;
  EXPECT_NEAR(eval::vertex_error_cm(b, pred, gt), 0, 1e-9);
  for (auto& p : pred) p[2] = axis_rotation(0, 0.3);  // the right hip
  const double e = eval::vertex_error_cm(b, pred, gt);
  EXPECT_GT(e, 1.0);  // the right leg's vertices move
  EXPECT_LT(e, 20.0);
  for (auto& p : pred) p = rest, p[0] = axis_rotation(1, 1.0);  // the root is ignored
  EXPECT_NEAR(eval::vertex_error_cm(b, pred, gt), 0, 1e-9);
}

}  // namespace
}  // namespace psp
