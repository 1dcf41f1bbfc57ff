// The MuJoCo body model: structure, kinematics against PSP's FK, and unforced dynamics.
#include "physics/physics_model.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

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
    for (int j = 0; j < kNumJoints; ++j) ASSERT_LT((joint_position(m, s, j) - fk.p_wj[size_t(j)]).norm(), 1e-9) << j;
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
  ASSERT_EQ(llt.info(), Eigen::Success);  // positive definite
  const Eigen::VectorXd qacc = -llt.solve(h);  // M qacc + h = 0, zero velocity
  EXPECT_LT((qacc.head<3>() - Eigen::Vector3d(0, -9.81, 0)).norm(), 0.01 * 9.81);  // free fall within 1 %
  EXPECT_LT(qacc.tail(m.nv() - 3).cwiseAbs().maxCoeff(), 1e-6);  // no joint moves by itself
}

TEST(PhysicsModel, ChildModelFromMassesAlone) {
  const ShapeSample kid = shape_space_body(embedded_tables(), 6, 'f');
  const auto seg = segments_from_masses(kid.shape, kid.segment_mass);
  const PhysicsModel m(kid.shape, seg);
  EXPECT_NEAR(m.total_mass(), kid.mass, 0.05);
  EXPECT_LT(m.total_mass(), 0.5 * embedded_tables().template_body.mass);
}

}  // namespace
}  // namespace psp::physics
