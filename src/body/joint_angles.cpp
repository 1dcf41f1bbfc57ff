#include "body/joint_angles.h"

#include <cmath>

#include "body/kinematics.h"

namespace psp::body {

namespace {
constexpr double kRadToDeg = 180.0 / M_PI;
// the bone below a hip or knee points down (-y) at rest; its direction after the rotation
Vec3 down(const Mat3& R) { return -R.col(1); }
}  // namespace

double hip_flexion_deg(const Mat3& R) {
  const Vec3 d = down(R);
  return std::atan2(d.z(), -d.y()) * kRadToDeg;
}

double knee_flexion_deg(const Mat3& R) {
  const Vec3 d = down(R);
  return std::atan2(-d.z(), -d.y()) * kRadToDeg;
}

double heading_deg(const Mat3& R_w) {
  const Vec3 z = R_w.col(2);
  return std::atan2(z.x(), z.z()) * kRadToDeg;
}

MotionAnalysis analyse_motion(const Motion& m) {
  MotionAnalysis a;
  const int n = m.n_frames();
  a.joints_w.resize(size_t(n));
  a.hip_flexion_deg.resize(size_t(n)), a.knee_flexion_deg.resize(size_t(n));
  a.pelvis_height_m.resize(size_t(n)), a.pelvis_heading_deg.resize(size_t(n));
  FkFrame fk;
  for (int t = 0; t < n; ++t) {
    const Mat3* R = m.frame(t);
    forward_kinematics(m.shape, R, m.root_w[size_t(t)], fk);
    a.joints_w[size_t(t)] = fk.p_wj;
    for (int s = 0; s < 2; ++s) {
      a.hip_flexion_deg[size_t(t)][size_t(s)] = hip_flexion_deg(R[kLHip + s]);
      a.knee_flexion_deg[size_t(t)][size_t(s)] = knee_flexion_deg(R[kLKnee + s]);
    }
    a.pelvis_height_m[size_t(t)] = m.root_w[size_t(t)].y();
    a.pelvis_heading_deg[size_t(t)] = heading_deg(fk.R_wj[kPelvis]);
  }
  return a;
}

}  // namespace psp::body
