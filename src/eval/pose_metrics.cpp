#include "eval/pose_metrics.h"

#include <cmath>

#include "body/kinematics.h"
#include "body/skinning.h"
#include "core/error.h"
#include "nn/pose_features.h"

namespace psp::eval {

namespace {

using nn::kIgnoredJoints;  // digest 4.1: the same set the estimators leave at identity
constexpr std::array<int, 4> kSip{1, 2, 16, 17};
constexpr double kRadToDeg = 180.0 / M_PI;

std::vector<body::FkFrame> reduced_fk(const body::BodyShape& body, const std::vector<Pose>& poses) {
  std::vector<body::FkFrame> out(poses.size());
  for (size_t t = 0; t < poses.size(); ++t) {
    Pose R = poses[t];
    for (int j : kIgnoredJoints) R[size_t(j)] = Mat3::Identity();
    body::forward_kinematics(body, R.data(), Vec3::Zero(), out[t]);
  }
  return out;
}

double jitter(const std::vector<body::FkFrame>& fk, double fps) {
  if (fk.size() < 4) return 0;
  double sum = 0;
  for (size_t t = 0; t + 3 < fk.size(); ++t)
    for (int j = 0; j < body::kNumJoints; ++j)
      sum += (fk[t + 3].p_wj[size_t(j)] - 3 * fk[t + 2].p_wj[size_t(j)] +
              3 * fk[t + 1].p_wj[size_t(j)] - fk[t].p_wj[size_t(j)])
                 .norm();
  return sum / double((fk.size() - 3) * body::kNumJoints) * fps * fps * fps / 1000.0;
}

}  // namespace

PoseErrors pose_errors(const body::BodyShape& body, const std::vector<Pose>& pred,
                       const std::vector<Pose>& gt, double fps) {
  if (pred.size() != gt.size() || pred.empty())
    throw Error("pose metrics: prediction and ground truth lengths differ or are empty");
  const auto fp = reduced_fk(body, pred), fg = reduced_fk(body, gt);
  PoseErrors e;
  e.frames = long(pred.size());
  for (size_t t = 0; t < pred.size(); ++t) {
    double sip = 0, ang = 0, pos = 0;
    for (int j = 0; j < body::kNumJoints; ++j) {
      const double a = geodesic_angle(fp[t].R_wj[size_t(j)], fg[t].R_wj[size_t(j)]) * kRadToDeg;
      ang += a;
      pos += (fp[t].p_wj[size_t(j)] - fg[t].p_wj[size_t(j)]).norm();
    }
    for (int j : kSip)
      sip += geodesic_angle(fp[t].R_wj[size_t(j)], fg[t].R_wj[size_t(j)]) * kRadToDeg;
    e.sip_deg += sip / kSip.size();
    e.angle_deg += ang / body::kNumJoints;
    e.joint_cm += pos / body::kNumJoints * 100;
  }
  e.sip_deg /= double(e.frames);
  e.angle_deg /= double(e.frames);
  e.joint_cm /= double(e.frames);
  e.jitter_kms3 = jitter(fp, fps);
  e.gt_jitter_kms3 = jitter(fg, fps);
  return e;
}

double vertex_error_cm(const body::BodyModel& body, const std::vector<Pose>& pred,
                       const std::vector<Pose>& gt) {
  if (pred.size() != gt.size() || pred.empty())
    throw Error("vertex error: prediction and ground truth lengths differ or are empty");
  std::vector<Vec3> vp, vg;
  double sum = 0;
  for (size_t t = 0; t < pred.size(); ++t) {
    Pose a = pred[t], b = gt[t];
    for (int j : kIgnoredJoints) a[size_t(j)] = b[size_t(j)] = Mat3::Identity();
    body::pose_mesh(body, a.data(), Vec3::Zero(), vp);
    body::pose_mesh(body, b.data(), Vec3::Zero(), vg);
    double s = 0;
    for (size_t k = 0; k < vp.size(); ++k) s += (vp[k] - vg[k]).norm();
    sum += s / double(vp.size());
  }
  return sum / double(pred.size()) * 100;
}

PoseErrors mean_errors(const std::vector<PoseErrors>& v) {
  PoseErrors m;
  long with_vertex = 0;
  if (v.empty()) return m;
  for (const PoseErrors& e : v) {
    m.sip_deg += e.sip_deg;
    m.angle_deg += e.angle_deg;
    m.joint_cm += e.joint_cm;
    m.jitter_kms3 += e.jitter_kms3;
    m.gt_jitter_kms3 += e.gt_jitter_kms3;
    if (e.vertex_cm >= 0)
      m.vertex_cm = (m.vertex_cm < 0 ? 0 : m.vertex_cm) + e.vertex_cm, ++with_vertex;
    m.frames += e.frames;
  }
  const double n = double(v.size());
  m.sip_deg /= n;
  m.angle_deg /= n;
  m.joint_cm /= n;
  m.jitter_kms3 /= n;
  m.gt_jitter_kms3 /= n;
  if (with_vertex) m.vertex_cm /= double(with_vertex);
  return m;
}

}  // namespace psp::eval
