#include "core/rotation.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/error.h"

namespace psp {

namespace {
constexpr double kSmallAngle = 1e-8;
}

Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Mat3 so3_exp(const Vec3& omega) {
  const double theta = omega.norm();
  const Mat3 K = skew(omega);
  if (theta < kSmallAngle) return Mat3::Identity() + K + 0.5 * K * K;  // Taylor, second order
  const double a = std::sin(theta) / theta;
  const double b = (1 - std::cos(theta)) / (theta * theta);
  return Mat3::Identity() + a * K + b * K * K;
}

Vec3 so3_log(const Mat3& R) {
  // through the quaternion: well conditioned at 0 and at pi, unlike acos((tr - 1) / 2)
  return rotvec_from_quat(quat_from_matrix(R));
}

Quat quat_from_matrix(const Mat3& R) {
  Quat q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

Quat quat_from_rotvec(const Vec3& omega) {
  const double theta = omega.norm();
  if (theta < kSmallAngle) {
    Quat q(1.0, 0.5 * omega.x(), 0.5 * omega.y(), 0.5 * omega.z());
    return q.normalized();
  }
  const Vec3 axis = omega / theta;
  const double s = std::sin(0.5 * theta);
  return Quat(std::cos(0.5 * theta), s * axis.x(), s * axis.y(), s * axis.z());
}

Vec3 rotvec_from_quat(const Quat& q_in) {
  Quat q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // theta in [0, pi]
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < kSmallAngle) return 2.0 * v / std::max(q.w(), kSmallAngle);  // theta ~ 2 s / w
  const double theta = 2.0 * std::atan2(s, q.w());
  return v * (theta / s);
}

Vec6 r6d_from_matrix(const Mat3& R) {
  Vec6 r;
  r << R.col(0), R.col(1);
  return r;
}

Mat3 matrix_from_r6d(const Vec6& r6d) {
  Vec3 c0 = r6d.head<3>(), c1 = r6d.tail<3>();
  const double n0 = c0.norm();
  if (!(n0 > 1e-12)) return Mat3::Identity();
  c0 /= n0;
  c1 -= c0.dot(c1) * c0;
  const double n1 = c1.norm();
  if (!(n1 > 1e-12)) return Mat3::Identity();
  c1 /= n1;
  Mat3 R;
  R << c0, c1, c0.cross(c1);
  return R;
}

EulerOrder EulerOrder::parse(std::string_view text) {
  EulerOrder o;
  bool ok = text.size() == 3;
  for (int i = 0; ok && i < 3; ++i) {
    const char c = char(std::toupper(static_cast<unsigned char>(text[i])));
    if (c < 'X' || c > 'Z')
      ok = false;
    else
      o.axis[i] = c - 'X';
  }
  // consecutive axes must differ; the first and last may coincide (proper Euler)
  if (ok) ok = o.axis[0] != o.axis[1] && o.axis[1] != o.axis[2];
  if (!ok)
    throw Error("Euler order: expected three axes such as ZXY or ZXZ, got '" + std::string(text) +
                "'");
  return o;
}

std::string EulerOrder::str() const {
  std::string s;
  for (int a : axis) s += char('X' + a);
  return s;
}

Mat3 axis_rotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Vec3::Unit(axis)).toRotationMatrix();
}

Mat3 euler_to_matrix(const Vec3& e, const EulerOrder& o) {
  return axis_rotation(o.axis[0], e[0]) * axis_rotation(o.axis[1], e[1]) *
         axis_rotation(o.axis[2], e[2]);
}

Mat3 euler_extrinsic_to_matrix(const Vec3& e, const EulerOrder& o) {
  return axis_rotation(o.axis[2], e[2]) * axis_rotation(o.axis[1], e[1]) *
         axis_rotation(o.axis[0], e[0]);
}

namespace {
// +1 if (i, j, k) is an even permutation of (0, 1, 2), else -1
double parity(int i, int j, int k) {
  return ((i == 0 && j == 1 && k == 2) || (i == 1 && j == 2 && k == 0) ||
          (i == 2 && j == 0 && k == 1))
             ? 1.0
             : -1.0;
}
}  // namespace

Vec3 matrix_to_euler(const Mat3& R, const EulerOrder& o) {
  const int i = o.axis[0], j = o.axis[1];
  Vec3 e;
  if (!o.proper()) {
    const int k = o.axis[2];
    const double s = parity(i, j, k);
    const double sb = std::clamp(s * R(i, k), -1.0, 1.0);
    e[1] = std::asin(sb);
    if (std::abs(sb) < 1 - 1e-12) {
      e[0] = std::atan2(-s * R(j, k), R(k, k));
      e[2] = std::atan2(-s * R(i, j), R(i, i));
    } else {  // gimbal lock: only e0 +- e2 is defined; put it all in e0
      e[0] = std::atan2(s * R(k, j), R(j, j));
      e[2] = 0;
    }
    return e;
  }
  const int k = 3 - i - j;  // the unused axis
  const double s = parity(i, j, k);
  const double cb = std::clamp(R(i, i), -1.0, 1.0);
  e[1] = std::acos(cb);
  if (std::abs(cb) < 1 - 1e-12) {
    e[0] = std::atan2(R(j, i), -s * R(k, i));
    e[2] = std::atan2(R(i, j), s * R(i, k));
  } else {  // lock: R = R_i(e0 +- e2); read it from the j-k block
    e[0] = std::atan2(s * R(k, j), R(j, j));
    e[2] = 0;
  }
  return e;
}

double geodesic_angle(const Mat3& R_a, const Mat3& R_b) {
  return so3_log(R_a.transpose() * R_b).norm();
}

double quat_angle(const Quat& a, const Quat& b) {
  // atan2 of the relative rotation: acos(|a.b|) would lose half the digits near 0
  const Quat d = a.normalized().conjugate() * b.normalized();
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

bool quat_near(const Quat& a, const Quat& b, double tol) { return quat_angle(a, b) <= tol; }

Quat slerp(const Quat& a, const Quat& b_in, double t) {
  Quat b = b_in;
  double d = a.dot(b);
  if (d < 0) {  // shorter arc
    b.coeffs() = -b.coeffs();
    d = -d;
  }
  if (d > 1 - 1e-12) {  // nearly equal: linear is exact enough and avoids 0/0
    Quat q(a.coeffs() * (1 - t) + b.coeffs() * t);
    return q.normalized();
  }
  const double theta = std::acos(std::min(1.0, d));
  const double s = std::sin(theta);
  const double wa = std::sin((1 - t) * theta) / s, wb = std::sin(t * theta) / s;
  Quat q(a.coeffs() * wa + b.coeffs() * wb);
  return q.normalized();
}

double vector_angle(const Vec3& a, const Vec3& b) {
  const double na = a.norm(), nb = b.norm();
  if (na < 1e-12 || nb < 1e-12) return 0.0;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Mat3 rotation_between(const Vec3& from, const Vec3& to) {
  return Quat::FromTwoVectors(from, to).toRotationMatrix();
}

Mat3 nearest_rotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Mat3 kabsch(const Vec3* a, const Vec3* b, const double* w, int n) {
  Mat3 H = Mat3::Zero();  // sum w b a^T; R = argmax tr(R^T H)
  for (int i = 0; i < n; ++i) H += w[i] * b[i] * a[i].transpose();
  return nearest_rotation(H);
}

double twist_angle(const Mat3& R, const Vec3& d) {
  const Quat q = quat_from_matrix(R);
  const double proj = q.vec().dot(d.normalized());
  return 2.0 * std::atan2(proj, q.w());
}

}  // namespace psp
