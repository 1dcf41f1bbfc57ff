// Retargeting recovers a known motion from a disguised copy of it: other names, other joint
// frames (a non-T-pose rest, as in Bandai), other proportions.
#include "retarget/retarget.h"

#include <gtest/gtest.h>

#include "body/kinematics.h"
#include "retarget/name_maps.h"
#include "test_util.h"

namespace psp::io {
using namespace psp::retarget;  // these tests read files and retarget them
namespace {

using namespace body;

// Mixamo names for the 24 joints (the "mixamo/noitom" family)
const char* kMixamo[kNumJoints] = {
    "mixamorig:Hips",        "mixamorig:LeftUpLeg",       "mixamorig:RightUpLeg",
    "mixamorig:Spine",       "mixamorig:LeftLeg",         "mixamorig:RightLeg",
    "mixamorig:Spine1",      "mixamorig:LeftFoot",        "mixamorig:RightFoot",
    "mixamorig:Spine2",      "mixamorig:LeftToeBase",     "mixamorig:RightToeBase",
    "mixamorig:Neck",        "mixamorig:LeftShoulder",    "mixamorig:RightShoulder",
    "mixamorig:Head",        "mixamorig:LeftArm",         "mixamorig:RightArm",
    "mixamorig:LeftForeArm", "mixamorig:RightForeArm",    "mixamorig:LeftHand",
    "mixamorig:RightHand",   "mixamorig:LeftHandMiddle1", "mixamorig:RightHandMiddle1"};

bool is_leaf(int j) {
  return j == kLFoot || j == kRFoot || j == kHead || j == kLHand || j == kRHand;
}

// The same motion on a source rig whose joint frames are rotated by O_j: G'_j = G_j O_j.
// Leaves share their parent's frame offset (their rest orientation relative to the parent is
// neutral, as in real rigs).
SourceMotion disguise(const Motion& m, std::mt19937& rng) {
  std::array<Mat3, kNumJoints> O;
  for (int j = 0; j < kNumJoints; ++j)
    O[size_t(j)] = is_leaf(j) ? O[size_t(kParents[size_t(j)])] : test::random_rotation(rng);
  SourceMotion s;
  s.file = "disguised";
  s.fps = m.fps;
  s.n_frames = m.n_frames();
  for (int j = 0; j < kNumJoints; ++j) {
    s.skeleton.names.push_back(kMixamo[j]);
    s.skeleton.parents.push_back(kParents[size_t(j)]);
    const Mat3 Op = j ? O[size_t(kParents[size_t(j)])] : Mat3::Identity();
    s.skeleton.offsets.push_back(j ? Vec3(Op.transpose() * m.shape.offsets[size_t(j)])
                                   : Vec3::Zero());
    s.skeleton.end_sites.push_back(Vec3::Zero());
  }
  for (int f = 0; f < m.n_frames(); ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      const Mat3 Op = j ? O[size_t(kParents[size_t(j)])] : Mat3::Identity();
      s.R_local.push_back(Op.transpose() * m.frame(f)[j] * O[size_t(j)]);
      s.t_local.push_back(j ? s.skeleton.offsets[size_t(j)] : m.root_w[size_t(f)]);
    }
  }
  return s;
}

// An idealised body: limbs on the axes, so the hinge conventions hold exactly.
BodyShape axis_body() {
  BodyShape b = template_body();
  auto set = [&](int j, Vec3 v) { b.offsets[size_t(j)] = v; };
  set(kLHip, {0.09, -0.08, 0});
  set(kRHip, {-0.09, -0.08, 0});
  set(kLKnee, {0, -0.4, 0});
  set(kRKnee, {0, -0.4, 0});
  set(kLAnkle, {0, -0.42, 0});
  set(kRAnkle, {0, -0.42, 0});
  set(kLFoot, {0, -0.06, 0.12});
  set(kRFoot, {0, -0.06, 0.12});
  set(kSpine1, {0, 0.12, 0});
  set(kSpine2, {0, 0.13, 0});
  set(kSpine3, {0, 0.06, 0});
  set(kNeck, {0, 0.21, 0});
  set(kHead, {0, 0.09, 0.03});
  set(kLCollar, {0.07, 0.11, 0});
  set(kRCollar, {-0.07, 0.11, 0});
  set(kLShoulder, {0.12, 0, 0});
  set(kRShoulder, {-0.12, 0, 0});
  set(kLElbow, {0.26, 0, 0});
  set(kRElbow, {-0.26, 0, 0});
  set(kLWrist, {0.26, 0, 0});
  set(kRWrist, {-0.26, 0, 0});
  set(kLHand, {0.09, 0, 0});
  set(kRHand, {-0.09, 0, 0});
  return b;
}

// a motion that obeys the anatomy the retargeter assumes: hinge knees (x) and elbows (y),
// ankles about their rest hinge, no twist in spine, neck, collars, wrists and hands
Motion anatomical_motion(const BodyShape& b, int n, std::mt19937& rng) {
  Motion m = test::random_motion(rng, n, 60, b, 0.8);
  const Vec3 ankle_axis =
      b.offsets[kLAnkle].normalized().cross(b.offsets[kLFoot].normalized()).normalized();
  for (int t = 0; t < n; ++t) {
    Mat3* R = m.frame(t);
    const double s = t / 60.0;
    R[kLKnee] = axis_rotation(0, 0.7 + 0.5 * std::sin(2 * s));
    R[kRKnee] = axis_rotation(0, 0.7 + 0.5 * std::sin(2.3 * s + 1));
    R[kLElbow] = axis_rotation(1, -(0.8 + 0.4 * std::sin(1.7 * s)));
    R[kRElbow] = axis_rotation(1, 0.8 + 0.4 * std::sin(1.9 * s + 2));
    R[kLAnkle] = Eigen::AngleAxisd(0.3 * std::sin(3 * s), ankle_axis).toRotationMatrix();
    R[kRAnkle] = Eigen::AngleAxisd(0.3 * std::sin(2.6 * s), ankle_axis).toRotationMatrix();
    for (int j : {kSpine1, kSpine2, kNeck, kLCollar, kRCollar, kLWrist, kRWrist, kLHand, kRHand}) {
      const Vec3 d = b.offsets[size_t(j == kSpine1                  ? kSpine2
                                      : j == kSpine2                ? kSpine3
                                      : j == kNeck                  ? kHead
                                      : j == kLCollar               ? kLShoulder
                                      : j == kRCollar               ? kRShoulder
                                      : j == kLWrist || j == kLHand ? kLHand
                                                                    : kRHand)]
                         .normalized();
      R[j] = rotation_between(d, R[j] * d);  // the swing part only: no twist about the bone
    }
  }
  return m;
}

TEST(Retarget, RecoversAKnownMotionFromADisguisedRig) {
  std::mt19937 rng(51);
  const BodyShape b = axis_body();
  const Motion truth = anatomical_motion(b, 240, rng);
  const SourceMotion src = disguise(truth, rng);
  const JointMap map = detect_joint_map(src.skeleton);
  EXPECT_EQ(map.family, "mixamo/noitom");
  RetargetParams p;
  p.fit_floor = false;
  RetargetReport rep;
  const Motion out = retarget_motion(src, map, b, p, &rep);
  ASSERT_EQ(out.n_frames(), truth.n_frames());
  EXPECT_LT(rep.mean_bone_error_deg, 1e-6);
  EXPECT_NEAR(rep.scale, 1.0, 1e-12);
  double worst = 0;
  for (int t = 0; t < out.n_frames(); ++t) {
    for (int j = 0; j < kNumJoints; ++j)
      worst = std::max(worst, geodesic_angle(out.frame(t)[j], truth.frame(t)[j]));
    ASSERT_LT((out.root_w[size_t(t)] - truth.root_w[size_t(t)]).norm(), 1e-9);
  }
  EXPECT_LT(worst, 1e-6) << "worst local rotation error (rad)";
}

// The motion on a rig of a built-in family: its names, random joint frames, and without the
// joints the family lacks (Bandai: Spine2 and the hands). The truth must hold those still
// (identity) and a joint left without a child in the rig keeps its parent's frame offset.
SourceMotion disguise_as_family(const Motion& m, const std::string& family, std::mt19937& rng) {
  const auto names = family_joint_names(family);
  std::array<int, kNumJoints> idx;  // source index per PSP joint, -1 when absent
  std::array<bool, kNumJoints> has_child{};
  for (int j = 1; j < kNumJoints; ++j)
    if (!names[size_t(j)].empty())
      for (int a = kParents[size_t(j)]; a >= 0; a = kParents[size_t(a)])
        has_child[size_t(a)] = true;
  std::array<Mat3, kNumJoints> O;
  SourceMotion s;
  s.file = family;
  s.fps = m.fps;
  s.n_frames = m.n_frames();
  std::array<int, kNumJoints> kept_parent{};
  for (int j = 0; j < kNumJoints; ++j) {
    idx[size_t(j)] = -1;
    if (names[size_t(j)].empty()) continue;
    int p = j ? kParents[size_t(j)] : -1;
    while (p >= 0 && idx[size_t(p)] < 0) p = kParents[size_t(p)];
    kept_parent[size_t(j)] = p;
    O[size_t(j)] = has_child[size_t(j)] || p < 0 ? test::random_rotation(rng) : O[size_t(p)];
    idx[size_t(j)] = s.skeleton.size();
    s.skeleton.names.push_back(names[size_t(j)]);
    s.skeleton.parents.push_back(p >= 0 ? idx[size_t(p)] : -1);
    s.skeleton.end_sites.push_back(Vec3::Zero());
  }
  const auto fk = forward_kinematics(m);
  const auto rest = m.shape.rest_positions();
  for (int j = 0; j < kNumJoints; ++j) {
    const int p = kept_parent[size_t(j)];
    if (idx[size_t(j)] < 0) continue;
    s.skeleton.offsets.push_back(
        p >= 0 ? Vec3(O[size_t(p)].transpose() * (rest[size_t(j)] - rest[size_t(p)]))
               : Vec3::Zero());
  }
  for (int f = 0; f < m.n_frames(); ++f) {
    const auto& R = fk[size_t(f)].R_wj;
    for (int j = 0; j < kNumJoints; ++j) {
      if (idx[size_t(j)] < 0) continue;
      const int p = kept_parent[size_t(j)];
      const Mat3 Gp = p >= 0 ? Mat3(R[size_t(p)] * O[size_t(p)]) : Mat3::Identity();
      s.R_local.push_back(Gp.transpose() * R[size_t(j)] * O[size_t(j)]);
      s.t_local.push_back(p >= 0 ? s.skeleton.offsets[size_t(idx[size_t(j)])]
                                 : m.root_w[size_t(f)]);
    }
  }
  return s;
}

class RetargetFamily : public ::testing::TestWithParam<const char*> {};

// Every built-in family: local rotations recovered exactly, also where the family lacks joints
// (before the fix, Bandai rigs gave Spine2 the opposite of Spine1's twist fix and the hands that
// of the wrists: a +-90 deg yaw pair on the spine and ~175 deg on a hand)
TEST_P(RetargetFamily, RecoversLocalRotationsWithTheFamilysJoints) {
  const std::string family = GetParam();
  std::mt19937 rng(61);
  const BodyShape b = axis_body();
  Motion truth = anatomical_motion(b, 240, rng);
  const auto names = family_joint_names(family);
  for (int t = 0; t < truth.n_frames(); ++t)
    for (int j = 1; j < kNumJoints; ++j)
      if (names[size_t(j)].empty()) truth.frame(t)[j] = Mat3::Identity();
  const SourceMotion src = disguise_as_family(truth, family, rng);
  const JointMap map = builtin_joint_map(src.skeleton, family);
  RetargetParams p;
  p.fit_floor = false;
  const Motion out = retarget_motion(src, map, b, p);
  std::array<double, kNumJoints> worst{};
  for (int t = 0; t < out.n_frames(); ++t)
    for (int j = 0; j < kNumJoints; ++j)
      worst[size_t(j)] =
          std::max(worst[size_t(j)], geodesic_angle(out.frame(t)[j], truth.frame(t)[j]));
  for (int j = 0; j < kNumJoints; ++j)
    EXPECT_LT(worst[size_t(j)], 1e-6) << family << " " << kJointNames[size_t(j)];
}

INSTANTIATE_TEST_SUITE_P(Families, RetargetFamily,
                         ::testing::Values("bandai", "cmu-bvh", "mixamo/noitom", "cmu-asf",
                                           "iclone", "daz", "unreal"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

TEST(Retarget, TwistFixIsWhatMakesTheRecoveryExact) {
  std::mt19937 rng(52);
  const BodyShape b = axis_body();
  const Motion truth = anatomical_motion(b, 120, rng);
  const SourceMotion src = disguise(truth, rng);
  RetargetParams p;
  p.fit_floor = false;
  p.fix_twist = false;
  const Motion out = retarget_motion(src, detect_joint_map(src.skeleton), b, p);
  double worst = 0;
  for (int t = 0; t < out.n_frames(); ++t)
    worst = std::max(worst, geodesic_angle(out.frame(t)[kLKnee], truth.frame(t)[kLKnee]));
  EXPECT_GT(worst, 0.05);  // without the anatomical rules the twist follows the rig's axes
}

TEST(Retarget, OtherProportionsKeepDirectionsAndScaleTranslation) {
  std::mt19937 rng(53);
  const BodyShape big = scale_to_height(template_body(), 1.9);
  const BodyShape small = scale_to_height(template_body(), 1.0);
  const Motion truth = test::random_motion(rng, 120, 60, big, 0.9);
  const SourceMotion src = disguise(truth, rng);
  RetargetParams p;
  p.fit_floor = false;
  p.upright_pelvis = false;  // random poses pass through standing ones; this test is about scale
  RetargetReport rep;
  const Motion out = retarget_motion(src, detect_joint_map(src.skeleton), small, p, &rep);
  EXPECT_NEAR(rep.scale, 1.0 / 1.9, 1e-9);
  EXPECT_LT(rep.max_bone_error_deg, 1e-6);
  const auto fk_src = forward_kinematics(truth);
  const auto fk_out = forward_kinematics(out);
  for (int t = 0; t < out.n_frames(); ++t) {
    for (int j = 1; j < kNumJoints; ++j) {
      const int pj = kParents[size_t(j)];
      const Vec3 a = fk_src[size_t(t)].p_wj[size_t(j)] - fk_src[size_t(t)].p_wj[size_t(pj)];
      const Vec3 c = fk_out[size_t(t)].p_wj[size_t(j)] - fk_out[size_t(t)].p_wj[size_t(pj)];
      ASSERT_LT(vector_angle(a, c), 1e-7) << j;  // same proportions up to scale: every bone agrees
    }
    ASSERT_LT((out.root_w[size_t(t)] - truth.root_w[size_t(t)] / 1.9).norm(), 1e-9);
  }
}

// A rig whose pelvis sits pitched in its hips: the source stands with vertical legs, its pelvis
// joint frame turned 20 deg forward and the hips flexed back to match (what a best fit gave on
// Bandai, iClone, HDM05: a crouching label for every standing frame). Standing comes out upright
// and the moving frames keep their motion relative to it.
TEST(Retarget, StandingComesOutUpright) {
  std::mt19937 rng(55);
  const BodyShape b = axis_body();
  Motion truth;
  truth.shape = b;
  truth.resize(120);
  const Mat3 tilt = axis_rotation(0, 0.35);  // 20 deg forward
  for (int t = 0; t < 120; ++t) {
    truth.root_w[size_t(t)] = b.offsets[0];
    Mat3* R = truth.frame(t);
    R[0] = tilt;
    R[kLHip] = R[kRHip] = tilt.transpose();  // thighs vertical
    R[kSpine1] = tilt.transpose();           // trunk upright
    if (t >= 60)
      R[kLHip] = tilt.transpose() * axis_rotation(0, -0.8 * std::sin((t - 60) / 20.0));  // a kick
  }
  // the rig: hips and spine placed as on the tilted pelvis, so the source's own rest is tilted
  SourceMotion src = disguise(truth, rng);
  RetargetParams p;
  p.fit_floor = false;
  RetargetReport rep;
  const Motion out = retarget_motion(src, detect_joint_map(src.skeleton), b, p, &rep);
  EXPECT_NEAR(rep.pelvis_turn_deg, -20.05, 0.1);
  EXPECT_LT(geodesic_angle(out.frame(10)[0], Mat3::Identity()), 1e-6);
  EXPECT_LT(geodesic_angle(out.frame(10)[kLHip], Mat3::Identity()), 1e-6);
  EXPECT_LT(geodesic_angle(out.frame(10)[kSpine1], Mat3::Identity()), 1e-6);
  EXPECT_LT(geodesic_angle(out.frame(100)[kLHip], axis_rotation(0, -0.8 * std::sin(40 / 20.0))),
            1e-6);
  p.upright_pelvis = false;
  const Motion raw = retarget_motion(src, detect_joint_map(src.skeleton), b, p);
  EXPECT_NEAR(geodesic_angle(raw.frame(10)[0], Mat3::Identity()), 0.35,
              1e-6);  // without it: tilted
}

TEST(Retarget, FloorFitPutsTheFeetOnTheFloor) {
  std::mt19937 rng(54);
  Motion truth = test::random_motion(rng, 90, 60, template_body(), 0.4);
  for (auto& r : truth.root_w) r.y() += 0.37;  // a source whose floor is not at 0
  const SourceMotion src = disguise(truth, rng);
  RetargetReport rep;
  const Motion out =
      retarget_motion(src, detect_joint_map(src.skeleton), template_body(), {}, &rep);
  EXPECT_NEAR(rep.lowest_foot_m, 0.0, 1e-9);
  EXPECT_LT(rep.floor_offset, -0.3);  // moved down by the 0.37 m the source floated
  double lo = 1e9;
  FkFrame fk;
  for (int t = 0; t < out.n_frames(); ++t) {
    forward_kinematics(out.shape, out.frame(t), out.root_w[size_t(t)], fk);
    for (const Vec3& q : foot_points_w(out.shape, fk)) lo = std::min(lo, q.y());
  }
  EXPECT_NEAR(lo, 0.0, 1e-9);
}

}  // namespace
}  // namespace psp::io
