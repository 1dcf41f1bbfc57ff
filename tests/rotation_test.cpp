#include "core/rotation.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "test_util.h"

namespace psp {
namespace {

constexpr int kTrials = 500;
using test::kTight;
const char* kAllOrders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",
                            "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};

TEST(Rotation, ExpLogRoundTrip) {
  std::mt19937 rng(1);
  for (int i = 0; i < kTrials; ++i) {
    const Mat3 R = test::random_rotation(rng);
    ASSERT_LT((so3_exp(so3_log(R)) - R).norm(), 1e-12);
    ASSERT_NEAR(R.determinant(), 1.0, 1e-12);
  }
}

TEST(Rotation, LogIsStableNearZeroAndPi) {
  for (double theta : {0.0, 1e-10, 1e-6, M_PI - 1e-6, M_PI - 1e-10, M_PI}) {
    const Vec3 w = Vec3(1, -2, 0.5).normalized() * theta;
    const Vec3 back = so3_log(so3_exp(w));
    ASSERT_NEAR(back.norm(), theta, 1e-9) << theta;
    ASSERT_LT((so3_exp(back) - so3_exp(w)).norm(), 1e-9) << theta;
  }
}

TEST(Rotation, ExpMatchesEigenAngleAxis) {
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < kTrials; ++i) {
    const Vec3 w(n(rng), n(rng), n(rng));
    const Mat3 ref = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    ASSERT_LT((so3_exp(w) - ref).norm(), 1e-12);
  }
}

TEST(Rotation, QuaternionConventionIsWxyz) {
  // 90 degrees about z: (w, x, y, z) = (cos 45, 0, 0, sin 45)
  const Quat q = quat_from_matrix(axis_rotation(2, M_PI / 2));
  EXPECT_NEAR(q.w(), std::sqrt(0.5), kTight);
  EXPECT_NEAR(q.z(), std::sqrt(0.5), kTight);
  EXPECT_NEAR(q.x(), 0.0, kTight);
  // and it rotates x onto y (right-handed)
  EXPECT_LT((q * Vec3::UnitX() - Vec3::UnitY()).norm(), kTight);
}

TEST(Rotation, QuaternionMatrixRotvecRoundTrips) {
  std::mt19937 rng(3);
  for (int i = 0; i < kTrials; ++i) {
    const Mat3 R = test::random_rotation(rng);
    const Quat q = quat_from_matrix(R);
    ASSERT_GE(q.w(), 0.0);
    ASSERT_LT((q.toRotationMatrix() - R).norm(), 1e-12);
    ASSERT_TRUE(quat_near(quat_from_rotvec(rotvec_from_quat(q)), q, 1e-10));
    ASSERT_LT((so3_log(R) - rotvec_from_quat(q)).norm(), 1e-10);
  }
}

TEST(Rotation, QuatNearIsSignTolerant) {
  std::mt19937 rng(4);
  const Quat q = quat_from_matrix(test::random_rotation(rng));
  Quat neg = q;
  neg.coeffs() = -neg.coeffs();
  EXPECT_TRUE(quat_near(q, neg, 1e-12));
  EXPECT_NEAR(quat_angle(q, neg), 0.0, 1e-7);
  const Quat other = quat_from_rotvec(Vec3(0.01, 0, 0)) * q;
  EXPECT_FALSE(quat_near(q, other, 0.005));
  EXPECT_NEAR(quat_angle(q, other), 0.01, 1e-9);
}

TEST(Rotation, SixDRoundTripAndGramSchmidt) {
  std::mt19937 rng(5);
  for (int i = 0; i < kTrials; ++i) {
    const Mat3 R = test::random_rotation(rng);
    const Vec6 r = r6d_from_matrix(R);
    ASSERT_LT((r.head<3>() - R.col(0)).norm(), kTight);  // first two columns
    ASSERT_LT((matrix_from_r6d(r) - R).norm(), 1e-12);
    // a perturbed 6D vector still decodes to a rotation
    Vec6 p = r * 2.0;
    p[4] += 0.3;
    const Mat3 D = matrix_from_r6d(p);
    ASSERT_LT((D.transpose() * D - Mat3::Identity()).norm(), 1e-12);
    ASSERT_NEAR(D.determinant(), 1.0, 1e-12);
  }
  EXPECT_TRUE(matrix_from_r6d(Vec6::Zero()).isIdentity());
}

TEST(Rotation, EulerAllOrdersRoundTrip) {
  std::mt19937 rng(6);
  for (const char* name : kAllOrders) {
    const EulerOrder o = EulerOrder::parse(name);
    EXPECT_EQ(o.str(), name);
    for (int i = 0; i < kTrials; ++i) {
      const Mat3 R = test::random_rotation(rng);
      const Vec3 e = matrix_to_euler(R, o);
      ASSERT_LT((euler_to_matrix(e, o) - R).norm(), 1e-10) << name;
      if (o.proper()) {
        ASSERT_GE(e[1], 0.0);
        ASSERT_LE(e[1], M_PI);
      } else {
        ASSERT_LE(std::abs(e[1]), M_PI / 2 + 1e-12);
      }
    }
  }
}

TEST(Rotation, EulerIntrinsicMeansProductInListedOrder) {
  const Vec3 e(0.3, -0.7, 1.1);
  const Mat3 R = euler_to_matrix(e, EulerOrder::parse("ZXY"));
  const Mat3 ref = axis_rotation(2, 0.3) * axis_rotation(0, -0.7) * axis_rotation(1, 1.1);
  EXPECT_LT((R - ref).norm(), kTight);
  // extrinsic XYZ applies X first: Rz Ry Rx
  const Mat3 X = euler_extrinsic_to_matrix(e, EulerOrder::parse("XYZ"));
  EXPECT_LT((X - axis_rotation(2, 1.1) * axis_rotation(1, -0.7) * axis_rotation(0, 0.3)).norm(),
            kTight);
}

TEST(Rotation, EulerGimbalLockStillReconstructs) {
  for (const char* name : kAllOrders) {
    const EulerOrder o = EulerOrder::parse(name);
    for (double mid : {M_PI / 2, -M_PI / 2, 0.0, M_PI}) {
      if (!o.proper() && std::abs(mid) > M_PI / 2 + 1e-9) continue;
      const Vec3 e(0.4, mid, -0.9);
      const Mat3 R = euler_to_matrix(e, o);
      ASSERT_LT((euler_to_matrix(matrix_to_euler(R, o), o) - R).norm(), 1e-9) << name << " " << mid;
    }
  }
}

TEST(Rotation, EulerOrderRejectsBadText) {
  EXPECT_THROW(EulerOrder::parse("XXY"), Error);
  EXPECT_THROW(EulerOrder::parse("XY"), Error);
  EXPECT_THROW(EulerOrder::parse("ABC"), Error);
  EXPECT_NO_THROW(EulerOrder::parse("zxy"));
}

TEST(Rotation, SlerpEndpointsMidpointAndShortArc) {
  std::mt19937 rng(7);
  for (int i = 0; i < kTrials; ++i) {
    const Quat a = quat_from_matrix(test::random_rotation(rng));
    const Quat b = quat_from_matrix(test::random_rotation(rng));
    ASSERT_TRUE(quat_near(slerp(a, b, 0), a, 1e-9));
    ASSERT_TRUE(quat_near(slerp(a, b, 1), b, 1e-9));
    const double full = quat_angle(a, b);
    ASSERT_NEAR(quat_angle(a, slerp(a, b, 0.5)), full / 2, 1e-9);
    ASSERT_NEAR(quat_angle(a, slerp(a, b, 0.25)), full / 4, 1e-9);
    Quat nb = b;  // the sign of b does not change the path
    nb.coeffs() = -nb.coeffs();
    ASSERT_TRUE(quat_near(slerp(a, b, 0.3), slerp(a, nb, 0.3), 1e-9));
  }
}

TEST(Rotation, GeodesicAngle) {
  std::mt19937 rng(8);
  for (int i = 0; i < kTrials; ++i) {
    const Mat3 R = test::random_rotation(rng);
    const Vec3 w = Vec3(0.2, -0.1, 0.4);
    ASSERT_NEAR(geodesic_angle(R, R * so3_exp(w)), w.norm(), 1e-10);
    ASSERT_NEAR(geodesic_angle(R, R), 0.0, 1e-7);
  }
  EXPECT_NEAR(geodesic_angle(Mat3::Identity(), axis_rotation(1, M_PI)), M_PI, 1e-9);
}

TEST(Rotation, RotationBetweenAndKabsch) {
  std::mt19937 rng(9);
  for (int i = 0; i < 100; ++i) {
    const Mat3 R = test::random_rotation(rng);
    const Vec3 a = Vec3(1, 2, -0.5).normalized();
    const Mat3 B = rotation_between(a, R * a);
    ASSERT_LT((B * a - R * a).norm(), 1e-12);
    Vec3 src[3] = {Vec3::UnitX(), Vec3(0.2, 1, 0), Vec3(0, 0.3, -1)};
    Vec3 dst[3];
    double w[3] = {1, 2, 0.5};
    for (int k = 0; k < 3; ++k) dst[k] = R * src[k];
    ASSERT_LT((kabsch(src, dst, w, 3) - R).norm(), 1e-10);
  }
}

TEST(Rotation, TwistAngleAboutAxis) {
  const Vec3 d = Vec3(0.3, -1, 0.2).normalized();
  const Mat3 twist = Eigen::AngleAxisd(0.7, d).toRotationMatrix();
  const Mat3 swing = rotation_between(d, Vec3(0.5, -1, 0.6));
  EXPECT_NEAR(twist_angle(swing * twist, d), 0.7, 1e-9);
  EXPECT_NEAR(twist_angle(swing, d), 0.0, 1e-9);
}

}  // namespace
}  // namespace psp
