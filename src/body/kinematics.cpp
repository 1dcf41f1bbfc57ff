#include "body/kinematics.h"

#include <algorithm>

namespace psp::body {

void forward_kinematics(const BodyShape& shape, const Mat3* R_local, const Vec3& root_w,
                        FkFrame& out) {
  out.R_wj[0] = R_local[0];
  out.p_wj[0] = root_w;
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kParents[j];  // parents precede children in SMPL order
    out.R_wj[j] = out.R_wj[p] * R_local[j];
    out.p_wj[j] = out.p_wj[p] + out.R_wj[p] * shape.offsets[j];
  }
}

std::array<Vec3, 4> foot_points_w(const BodyShape& shape, const FkFrame& fk) {
  std::array<Vec3, 4> pts;
  for (int side = 0; side < 2; ++side) {
    const int ankle = side == 0 ? kLAnkle : kRAnkle, foot = side == 0 ? kLFoot : kRFoot;
    pts[2 * side] = fk.p_wj[ankle] + fk.R_wj[ankle] * shape.feet[side].heel_j;
    pts[2 * side + 1] = fk.p_wj[foot] + fk.R_wj[foot] * shape.feet[side].toe_j;
  }
  return pts;
}

std::vector<FkFrame> forward_kinematics(const Motion& m) {
  std::vector<FkFrame> fk(size_t(m.n_frames()));
  for (int f = 0; f < m.n_frames(); ++f)
    forward_kinematics(m.shape, m.frame(f), m.root_w[f], fk[f]);
  return fk;
}

std::vector<std::array<Vec3, kNumJoints>> joint_velocities(const std::vector<FkFrame>& fk,
                                                           double fps) {
  const int n = int(fk.size());
  std::vector<std::array<Vec3, kNumJoints>> v(fk.size());
  for (int t = 0; t < n; ++t) {
    const int a = std::max(t - 1, 0), b = std::min(t + 1, n - 1);
    const double scale = b > a ? fps / (b - a) : 0.0;
    for (int j = 0; j < kNumJoints; ++j) v[t][j] = (fk[b].p_wj[j] - fk[a].p_wj[j]) * scale;
  }
  return v;
}

std::vector<std::array<Vec3, kNumJoints>> joint_accelerations(const std::vector<FkFrame>& fk,
                                                              double fps) {
  const int n = int(fk.size());
  std::vector<std::array<Vec3, kNumJoints>> acc(fk.size());
  for (int t = 0; t < n; ++t) {
    const int c = std::clamp(t, 1, std::max(n - 2, 1));
    for (int j = 0; j < kNumJoints; ++j) {
      acc[t][j] =
          n < 3 ? Vec3::Zero()
                : Vec3((fk[c + 1].p_wj[j] - 2 * fk[c].p_wj[j] + fk[c - 1].p_wj[j]) * fps * fps);
    }
  }
  return acc;
}

}  // namespace psp::body
