// The MuJoCo body model: structure, kinematics against PSP's FK, and unforced dynamics.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "body/user_body.h"
#include "physics/physics_model.h"
#include "test_util.h"

namespace psp::physics {
namespace {

using namespace body;

TEST(PhysicsModel, TemplateModelHasTheSkeletonAndMasses) {
  const BodyTables& t = embedded_tables();
  const PhysicsModel m(t.template_body.shape, t.template_segments);
  EXPECT_EQ(m.nq(), 7 + 23 * 4);
  EXPECT_EQ(m.nv(), 6 + 23 * 3);
  double sum = 0;
  for (const auto& s : t.template_segments) sum += std::max(s.mass, 1e-3);
  EXPECT_NEAR(m.total_mass(), sum, 1e-6);
  EXPECT_NEAR(m.total_mass(), t.template_body.mass, 0.01);
}

TEST(PhysicsModel, KinematicsMatchPspForwardKinematics) {
  std::mt19937 rng(81);
  const BodyShape kid = scale_to_height(template_body(), 1.1);
  const PhysicsModel m(kid, template_segments_at(1.1));
  PhysicsState s(m);
  const Motion mo = test::random_motion(rng, 20, 60, kid, 1.0);
  FkFrame fk;
  for (int f = 0; f < mo.n_frames(); ++f) {
    set_pose(m, s, mo.frame(f), mo.root_w[size_t(f)]);
    forward_kinematics(kid, mo.frame(f), mo.root_w[size_t(f)], fk);
    for (int j = 0; j < kNumJoints; ++j)
      ASSERT_LT((joint_position(m, s, j) - fk.p_wj[size_t(j)]).norm(), 1e-9) << j;
  }
}

TEST(PhysicsModel, UnforcedBodyFallsAtG) {
  std::mt19937 rng(82);
  const BodyTables& t = embedded_tables();
  const PhysicsModel m(t.template_body.shape, t.template_segments);
  PhysicsState s(m);
  const Motion mo = test::random_motion(rng, 2, 60, template_body(), 0.8);
  set_pose(m, s, mo.frame(1), mo.root_w[1]);
  Eigen::MatrixXd M;
  Eigen::VectorXd h;
  mass_matrix_and_bias(m, s, M, h);
  EXPECT_LT((M - M.transpose()).norm(), 1e-9 * M.norm());
  Eigen::LLT<Eigen::MatrixXd> llt(M);
  ASSERT_EQ(llt.info(), Eigen::Success);       // positive definite
  const Eigen::VectorXd qacc = -llt.solve(h);  // M qacc + h = 0, zero velocity
  EXPECT_LT((qacc.head<3>() - Eigen::Vector3d(0, -9.81, 0)).norm(),
            0.01 * 9.81);                                        // free fall within 1 %
  EXPECT_LT(qacc.tail(m.nv() - 3).cwiseAbs().maxCoeff(), 1e-6);  // no joint moves by itself
}

TEST(PhysicsModel, ChildModelFromMassesAlone) {
  const ShapeSample kid = shape_space_body(embedded_tables(), 6, 'f');
  const auto seg = body::segments_from_masses(kid.shape, kid.segment_mass);
  const PhysicsModel m(kid.shape, seg);
  EXPECT_NEAR(m.total_mass(), kid.mass, 0.05);
  EXPECT_LT(m.total_mass(), 0.5 * embedded_tables().template_body.mass);
}

}  // namespace
}  // namespace psp::physics

#include "physics/optimizer.h"

namespace psp::physics {
namespace {

struct Rig {
  PhysicsModel model;
  std::array<Mat3, body::kNumJoints> rest;
  explicit Rig(const body::BodyShape& s,
               const std::array<body::SegmentInertia, body::kNumJoints>& seg)
      : model(s, seg) {
    rest.fill(Mat3::Identity());
  }
};

TEST(Optimizer, FreeFallAcceleratesAtG) {
  const body::BodyTables& t = body::embedded_tables();
  Rig rig(t.template_body.shape, t.template_segments);
  OptimizerParams p;
  OptimizerState s(rig.model);
  optimizer_reset(rig.model, s, rig.rest.data(), Vec3::Zero());
  s.qpos[1] += 2.0;  // 2 m above the floor
  FrameInput in;
  in.R_local_ref = rig.rest.data();
  FrameOutput out;
  std::vector<double> y;
  for (int f = 0; f < 20; ++f) {
    optimizer_step(rig.model, p, s, in, out);
    y.push_back(out.root_w.y());
  }
  for (size_t f = 2; f < y.size(); ++f) {
    const double acc = (y[f] - 2 * y[f - 1] + y[f - 2]) / (p.dt * p.dt);
    EXPECT_NEAR(acc, -9.81, 0.01 * 9.81) << f;
  }
  EXPECT_EQ(s.qp_failures, 0);
}

TEST(Optimizer, StandingStaysPutAndCarriesItsWeight) {
  const body::BodyTables& t = body::embedded_tables();
  for (double height : {1.768, 1.1}) {
    const body::BodyShape shape = body::scale_to_height(t.template_body.shape, height);
    Rig rig(shape, body::template_segments_at(height));
    OptimizerParams p;
    OptimizerState s(rig.model);
    optimizer_reset(rig.model, s, rig.rest.data(), Vec3::Zero());
    std::array<Vec3, body::kNumJoints> v0;
    v0.fill(Vec3::Zero());
    FrameInput in;
    in.R_local_ref = rig.rest.data();
    in.v_ref = &v0;
    in.contact[0] = in.contact[1] = 1.0;
    FrameOutput out;
    optimizer_step(rig.model, p, s, in, out);
    const Vec3 start = out.root_w;
    double grf_err = 0;
    for (int f = 1; f < 600; ++f) {  // 10 s
      optimizer_step(rig.model, p, s, in, out);
      grf_err = std::max(
          grf_err, std::abs((out.grf[0] + out.grf[1]).y() / (rig.model.total_mass() * 9.81) - 1));
    }
    EXPECT_LT((out.root_w - start).norm(), 1e-3) << height;
    EXPECT_LT(grf_err, 0.02) << height;
    EXPECT_TRUE(out.foot_contact[0] && out.foot_contact[1]);
    EXPECT_EQ(s.qp_failures, 0);
    std::printf("[ physics ] standing %.2f m body, 10 s: drift %.3f mm, GRF/mg - 1 max %.4f\n",
                height, 1000 * (out.root_w - start).norm(), grf_err);
  }
}

// the rest pose held with the same reference velocities and foot contact in every frame from the
// origin: how far the root goes between the first and the last of `frames` frames (no QP fails)
Vec3 root_travel(const Rig& rig, const OptimizerParams& p,
                 const std::array<Vec3, body::kNumJoints>& v_ref, double contact, int frames) {
  OptimizerState s(rig.model);
  optimizer_reset(rig.model, s, rig.rest.data(), Vec3::Zero());
  FrameInput in;
  in.R_local_ref = rig.rest.data();
  in.v_ref = &v_ref;
  in.contact[0] = in.contact[1] = contact;
  FrameOutput out;
  optimizer_step(rig.model, p, s, in, out);
  const Vec3 start = out.root_w;
  for (int f = 1; f < frames; ++f) optimizer_step(rig.model, p, s, in, out);
  EXPECT_EQ(s.qp_failures, 0);
  return out.root_w - start;
}

// the reference velocities of the networks carry biases: upward, they used to lift the body off
// the floor (the soles leave the contact margin, the root's residual force carries it); a foot
// predicted in contact is now pulled onto the floor (OptimizerParams::coeff_floor)
TEST(Optimizer, UpwardBiasedVelocitiesDoNotLiftAStandingBody) {
  const body::BodyShape shape =
      body::scale_to_height(body::embedded_tables().template_body.shape, 1.14);
  Rig rig(shape, body::template_segments_at(1.14));
  std::array<Vec3, body::kNumJoints> v_bias;
  v_bias.fill(Vec3(0, 0.05, 0));  // 5 cm/s upward on every joint
  auto rise = [&](double coeff_floor) {
    OptimizerParams p;
    p.coeff_floor = coeff_floor;
    // in contact, not certain (the foot bounds let it move)
    return root_travel(rig, p, v_bias, 0.7, 600).y();
  };
  const double pip_like = rise(0), ours = rise(OptimizerParams{}.coeff_floor);
  std::printf(
      "[ physics ] 10 s of +5 cm/s reference bias: pelvis rises %.1f cm without the floor rows, "
      "%.2f cm with\n",
      100 * pip_like, 100 * ours);
  EXPECT_GT(pip_like, 0.05);
  EXPECT_LT(std::abs(ours), 0.01);
}

// coeff_jvel_root weighs the pelvis's velocity row against the other joints': asked to move while
// every other joint is asked to stay, a heavier pelvis row carries the body further towards it
TEST(Optimizer, ThePelvisRowWeightTradesItsVelocityAgainstTheOthers) {
  const body::BodyShape shape = body::embedded_tables().template_body.shape;
  Rig rig(shape, body::template_segments_at(shape.height));
  std::array<Vec3, body::kNumJoints> v_ref;
  v_ref.fill(Vec3::Zero());
  v_ref[0] = Vec3(0.5, 0, 0);  // the pelvis sideways at 0.5 m/s
  auto moved = [&](double root_weight) {
    OptimizerParams p;
    p.coeff_jvel_root = root_weight;
    return root_travel(rig, p, v_ref, 1.0, 60).x();
  };
  const double plain = moved(1), heavy = moved(16);
  std::printf(
      "[ physics ] 1 s of the pelvis alone asked to move 0.5 m: %.1f cm, x16 weight %.1f cm\n",
      100 * plain, 100 * heavy);
  EXPECT_GT(heavy, 1.5 * plain);
  EXPECT_LT(heavy, 0.5);  // never further than asked
  OptimizerParams bad;
  bad.coeff_jvel_root = -1;
  std::string why;
  EXPECT_FALSE(bad.validate(&why));
}

}  // namespace
}  // namespace psp::physics

#include "core/error.h"
#include "eval/physics_track.h"
#include "io/data_dir.h"
#include "retarget/motion_file.h"
#include "synth/contact_translation.h"

namespace psp::physics {
namespace {

// the ground-truth walk tracked on a 1.1 m body: the body's own model against the template's
TEST(Optimizer, ShapeAwareModelTracksAChildBetterThanTheTemplate) {
  std::string walk;
  try {
    walk = io::unpack_archive(io::resolve_data_dir() + "/mocap/bandai-namco-1.tar.xz") +
           "/Bandai-Namco-Research-Motiondataset-1/data/dataset-1_walk_normal_001.bvh";
  } catch (const Error&) {
    GTEST_SKIP() << "shared data not found (../shared/data or PSP_DATA_DIR): skipped";
  }
  const body::BodyTables& t = body::embedded_tables();
  const body::BodyShape child = body::scale_to_height(t.template_body.shape, 1.1);
  synth::ContactTranslation ct;
  const body::Motion gt = synth::replay_on_body(retarget::load_motion(walk), child, {}, &ct);
  const eval::TrackStats a =
      eval::track_ground_truth(PhysicsModel(child, body::template_segments_at(1.1)), gt, ct);
  const eval::TrackStats b =
      eval::track_ground_truth(PhysicsModel(t.template_body.shape, t.template_segments), gt, ct);
  const double own = a.end_error, tmpl = b.end_error, slip_own = a.slip, slip_tmpl = b.slip;
  EXPECT_LT(a.penetration, 0.01);  // no foot point more than 1 cm below the floor
  EXPECT_EQ(a.qp_failures, 0);
  std::printf(
      "[ physics ] 1.1 m child, %.1f s walk: translation error %.1f cm shape-aware, %.1f cm "
      "template; "
      "stance slip %.2f / %.2f cm\n",
      gt.duration(), 100 * own, 100 * tmpl, 100 * slip_own, 100 * slip_tmpl);
  EXPECT_LT(own, 0.25 * tmpl);
  EXPECT_LT(own, 0.3);
  EXPECT_LT(slip_own, 0.01);
}

}  // namespace
}  // namespace psp::physics

namespace psp::physics {
namespace {

// a body lying on its back: the joints at the floor hold it up (no foot contact at all)
TEST(Optimizer, JointsAtTheFloorCarryALyingBody) {
  const body::BodyTables& t = body::embedded_tables();
  const PhysicsModel m(t.template_body.shape, t.template_segments);
  OptimizerState s(m);
  std::array<Mat3, body::kNumJoints> pose;
  pose.fill(Mat3::Identity());
  pose[0] = axis_rotation(0, -M_PI / 2);  // pitched back: lying face up along -z
  optimizer_reset(m, s, pose.data(), Vec3::Zero());
  // put the back on the floor: the lowest candidate joint at the joint floor height
  set_pose(m, s.phys, pose.data(), Vec3(s.qpos[0], s.qpos[1], s.qpos[2]));
  double lowest = 1e9;
  for (int j : {int(body::kSpine1), int(body::kSpine2), int(body::kSpine3), int(body::kLHip),
                int(body::kHead)})
    lowest = std::min(lowest, joint_position(m, s.phys, j).y());
  s.qpos[1] += -t.template_body.shape.feet[0].toe_j.y() - lowest - 1e-3;
  FrameInput in;
  in.R_local_ref = pose.data();
  FrameOutput out;
  optimizer_step(m, {}, s, in, out);
  const double y0 = out.root_w.y();
  for (int f = 0; f < 300; ++f) optimizer_step(m, {}, s, in, out);
  EXPECT_GT(out.root_w.y(), y0 - 0.02);  // did not fall through the floor
  EXPECT_EQ(s.qp_failures, 0);
}

}  // namespace
}  // namespace psp::physics

namespace psp::physics {
namespace {

// issue 17: a params error names the field that is wrong and its value, not a list of rules
TEST(Params, ValidationNamesTheOffendingField) {
  OptimizerParams p;
  std::string err;
  ASSERT_TRUE(p.validate(&err));
  p.mu = std::nan("");
  ASSERT_FALSE(p.validate(&err));
  EXPECT_EQ(err, "mu = nan: must be > 0");
  p = OptimizerParams{};
  p.dt = 0.5;
  p.kd_floor = -1;  // the first broken rule is reported
  ASSERT_FALSE(p.validate(&err));
  EXPECT_EQ(err, "kd_floor = -1: must be >= 0");
  QpParams q;
  q.max_iterations = 0;
  ASSERT_FALSE(q.validate(&err));
  EXPECT_EQ(err, "max_iterations = 0: must be > 0");
}

// psp eval --physics-set: members by name; a wrong name, number or value is named
TEST(Params, SetByNameNamesWhatIsWrong) {
  OptimizerParams p;
  set_optimizer_params(p, "kp_angular=4800,coeff_jvel=0.5");
  EXPECT_EQ(p.kp_angular, 4800);
  EXPECT_EQ(p.coeff_jvel, 0.5);
  EXPECT_EQ(p.kd_angular, OptimizerParams{}.kd_angular);
  set_optimizer_params(p, "");  // nothing to set
  EXPECT_EQ(p.kp_angular, 4800);
  auto message = [](const std::string& list) {
    OptimizerParams q;
    try {
      set_optimizer_params(q, list);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("kp_angle=1").find("'kp_angle': no such parameter"), std::string::npos);
  EXPECT_NE(message("mu=0.5x").find("'0.5x' is not a number"), std::string::npos);
  EXPECT_NE(message("mu").find("'mu': '' is not a number"), std::string::npos);
  EXPECT_NE(message("mu=-1").find("mu = -1: must be > 0"), std::string::npos);
}

}  // namespace
}  // namespace psp::physics
