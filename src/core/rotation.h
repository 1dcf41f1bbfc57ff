// Rotation maths and the project's conventions, stated once.
//
// Conventions (everywhere in PSP):
// - World / model frame M: x = subject's left, y = up, z = forward, metres, right-handed (SMPL).
// - A rotation matrix R_ab maps b-frame coordinates into the a frame: v_a = R_ab * v_b.
// - Quaternions are written and stored as (w, x, y, z), Hamilton product, unit norm.
//   In code they are Eigen::Quaterniond, which is constructed as Quaterniond(w, x, y, z)
//   (Eigen's internal memory order x, y, z, w never leaves this header's functions);
//   q and -q are the same rotation: compare with quat_near().
// - Axis-angle / rotation vector: omega = theta * axis (radians), the SO(3) log.
// - 6D rotation (Zhou et al. 2019): the first two columns of R, stored [c0(3), c1(3)].
// - Euler angles: an order string of three axes, e.g. "ZXY". Intrinsic (the default, BVH):
//   R = R_Z(a0) * R_X(a1) * R_Y(a2), angles in the order of the string. Extrinsic (ASF/AMC):
//   the axes are fixed; the first is applied first, R = R_Y(a2) * R_X(a1) * R_Z(a0).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string_view>

namespace psp {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Gravity in the world frame (m/s^2); y is up.
inline const Vec3 kGravity_w{0.0, -9.81, 0.0};

// ---- conversions --------------------------------------------------------------------------

/// Rotation vector (theta * axis, radians) to matrix: the SO(3) exponential (Rodrigues).
Mat3 so3_exp(const Vec3& omega);
/// Matrix to rotation vector with theta in [0, pi]: the SO(3) logarithm, stable near 0 and pi.
Vec3 so3_log(const Mat3& R);
/// Skew-symmetric matrix [v]x, so that [v]x * u = v x u.
Mat3 skew(const Vec3& v);

/// Quaternion (w, x, y, z) from a matrix; the result has w >= 0.
Quat quat_from_matrix(const Mat3& R);
/// Quaternion from a rotation vector.
Quat quat_from_rotvec(const Vec3& omega);
/// Rotation vector from a quaternion (theta in [0, pi]).
Vec3 rotvec_from_quat(const Quat& q);

/// 6D representation: the first two columns of R, [c0; c1].
Vec6 r6d_from_matrix(const Mat3& R);
/// Back to a matrix by Gram-Schmidt; degenerate input (zero or parallel columns) gives identity.
Mat3 matrix_from_r6d(const Vec6& r6d);

/// Euler order: three axes 0 = X, 1 = Y, 2 = Z. Tait-Bryan (all distinct) or proper (a b a).
struct EulerOrder {
  int axis[3] = {2, 0, 1};  // ZXY
  /// Parses "XYZ", "zxy", "ZXZ", ...; throws psp::Error on anything else.
  static EulerOrder parse(std::string_view text);
  std::string str() const;
  bool proper() const { return axis[0] == axis[2]; }
};

/// Intrinsic Euler angles (radians) to matrix: R = R_a0(e0) R_a1(e1) R_a2(e2).
Mat3 euler_to_matrix(const Vec3& angles, const EulerOrder& order);
/// Matrix to intrinsic Euler angles. Tait-Bryan: middle angle in [-pi/2, pi/2]; proper: middle in
/// [0, pi]. At gimbal lock the last angle is set to 0.
Vec3 matrix_to_euler(const Mat3& R, const EulerOrder& order);
/// Extrinsic (fixed-axis) Euler angles: the first axis is applied first.
Mat3 euler_extrinsic_to_matrix(const Vec3& angles, const EulerOrder& order);

/// Elementary rotation about axis 0/1/2 by angle (radians).
Mat3 axis_rotation(int axis, double angle);

// ---- metrics and interpolation ------------------------------------------------------------

/// Geodesic angle between two rotations, in [0, pi] radians.
double geodesic_angle(const Mat3& R_a, const Mat3& R_b);
/// Angle between two rotations given as quaternions; sign-tolerant.
double quat_angle(const Quat& a, const Quat& b);
/// True if a and b are the same rotation within tol radians (q and -q are equal).
bool quat_near(const Quat& a, const Quat& b, double tol);
/// Spherical linear interpolation along the shorter arc; t in [0, 1].
Quat slerp(const Quat& a, const Quat& b, double t);
/// Angle between two vectors in radians; 0 if either is (nearly) zero.
double vector_angle(const Vec3& a, const Vec3& b);

/// Smallest rotation taking direction `from` onto direction `to` (both nonzero).
Mat3 rotation_between(const Vec3& from, const Vec3& to);
/// Re-orthonormalise a nearly-rotation matrix (polar projection via SVD), det = +1.
Mat3 nearest_rotation(const Mat3& M);
/// Weighted Kabsch: the rotation R minimising sum w_i |R a_i - b_i|^2.
Mat3 kabsch(const Vec3* a, const Vec3* b, const double* w, int n);
/// Swing-twist split about unit axis d: R = swing * twist, twist about d; returns twist angle.
double twist_angle(const Mat3& R, const Vec3& d);

}  // namespace psp
