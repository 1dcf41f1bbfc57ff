#include "body/imu_sites.h"

#include "core/error.h"

namespace psp::body {

const std::array<int, kImus> kImuJoints = {kLElbow, kRElbow, kLKnee, kRKnee, kHead, kPelvis};

namespace {

// the vertex maximising score among those mostly moved by `joint` whose position along the bone
// (joint -> child) falls in [t0, t1]; `lateral_max` bounds the distance from the bone line
int pick(const BodyModel& b, int joint, int child, double t0, double t1, const Vec3& outward,
         double lateral_max) {
  const auto J = b.shape.rest_positions();
  const Vec3 a = J[size_t(joint)], d = J[size_t(child)] - a;
  int best = -1;
  double best_score = -1e9;
  for (size_t i = 0; i < b.mesh.rest.size(); ++i) {
    if (b.mesh.skin.joint[i][0] != joint || b.mesh.skin.weight[i][0] < 0.6) continue;
    const Vec3 r = b.mesh.rest[i] - a;
    const double t = r.dot(d) / d.squaredNorm();
    if (t < t0 || t > t1) continue;
    const Vec3 perp = r - t * d;
    if (perp.norm() > lateral_max) continue;
    const double score = perp.dot(outward);
    if (score > best_score) {
      best_score = score;
      best = int(i);
    }
  }
  if (best < 0)
    throw Error("IMU site: no vertex found on joint " + std::string(kJointNames[size_t(joint)]));
  return best;
}

}  // namespace

std::array<int, kImus> choose_imu_vertices(const BodyModel& b) {
  std::array<int, kImus> v;
  // forearms: palms face down in the T-pose, so the back of the forearm is up (+y)
  v[0] = pick(b, kLElbow, kLWrist, 0.8, 0.9, Vec3::UnitY(), 0.1);
  v[1] = pick(b, kRElbow, kRWrist, 0.8, 0.9, Vec3::UnitY(), 0.1);
  // shins: the front (+z) just below the knee
  v[2] = pick(b, kLKnee, kLAnkle, 0.15, 0.25, Vec3::UnitZ(), 0.1);
  v[3] = pick(b, kRKnee, kRAnkle, 0.15, 0.25, Vec3::UnitZ(), 0.1);
  // forehead: front of the head, on the midline, above the head joint (the Head -> top line)
  const auto J = b.shape.rest_positions();
  const double top = J[kHead].y() + b.shape.head_top;
  int best = -1;
  for (size_t i = 0; i < b.mesh.rest.size(); ++i) {
    const Vec3& p = b.mesh.rest[i];
    if (b.mesh.skin.joint[i][0] != kHead || std::abs(p.x()) > 0.01) continue;
    const double u = (p.y() - J[kHead].y()) / (top - J[kHead].y());
    if (u < 0.62 || u > 0.72) continue;
    if (best < 0 || p.z() > b.mesh.rest[size_t(best)].z()) best = int(i);
  }
  if (best < 0) throw Error("IMU site: no forehead vertex found");
  v[4] = best;
  // sacrum: the back (-z) of the pelvis, on the midline, a little above the pelvis joint
  best = -1;
  for (size_t i = 0; i < b.mesh.rest.size(); ++i) {
    const Vec3& p = b.mesh.rest[i];
    if (b.mesh.skin.joint[i][0] != kPelvis || std::abs(p.x()) > 0.01) continue;
    if (std::abs(p.y() - J[kPelvis].y()) > 0.03 * b.shape.height) continue;
    if (best < 0 || p.z() < b.mesh.rest[size_t(best)].z()) best = int(i);
  }
  if (best < 0) throw Error("IMU site: no sacrum vertex found");
  v[5] = best;
  return v;
}

std::array<ImuSite, kImus> imu_sites(const BodyModel& b, const std::array<int, kImus>& vertices) {
  const auto J = b.shape.rest_positions();
  std::array<ImuSite, kImus> s;
  for (int k = 0; k < kImus; ++k) {
    if (vertices[size_t(k)] < 0 || vertices[size_t(k)] >= int(b.mesh.rest.size()))
      throw Error("IMU site " + std::string(kImuNames[size_t(k)]) + ": vertex index out of range");
    s[size_t(k)].vertex = vertices[size_t(k)];
    s[size_t(k)].joint = kImuJoints[size_t(k)];
    s[size_t(k)].offset_j =
        b.mesh.rest[size_t(vertices[size_t(k)])] - J[size_t(kImuJoints[size_t(k)])];
  }
  return s;
}

Mat3 npose_bone(int sensor) {
  Mat3 R = Mat3::Identity();
  if (sensor == 0) R << 0, 1, 0, -1, 0, 0, 0, 0, 1;  // left forearm
  if (sensor == 1) R << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // right forearm
  return R;
}

}  // namespace psp::body
