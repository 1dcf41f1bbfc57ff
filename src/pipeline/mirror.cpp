#include "pipeline/mirror.h"

namespace psp::pipeline {

namespace {
const Mat3 kS = Vec3(-1, 1, 1).asDiagonal();
}

int mirror_imu(int i) {
  static constexpr std::array<int, kImus> m = {1, 0, 3, 2, 4, 5};  // core/imu_frame.h order
  return m[size_t(i)];
}

void mirror_frame(const ImuFrame& in, ImuFrame& out) {
  for (int i = 0; i < kImus; ++i) {
    const auto k = size_t(mirror_imu(i)), o = size_t(i);
    out.R_mb[o] = kS * in.R_mb[k] * kS;
    out.acc_m[o] = kS * in.acc_m[k];
    out.gyro_m[o] = -(kS * in.gyro_m[k]);
  }
}

std::array<float, body::kNumBones> mirror_bones(const std::array<float, body::kNumBones>& b) {
  std::array<float, body::kNumBones> out{};
  for (int k = 0; k < body::kNumBones; ++k)
    out[size_t(k)] = b[size_t(body::mirror_joint(k + 1) - 1)];
  return out;
}

void mirror_leaf_vectors(const float* in, float* out) {
  for (int i = 0; i < kImus - 1; ++i) {
    const int k = mirror_imu(i);
    out[3 * i] = -in[3 * k];
    out[3 * i + 1] = in[3 * k + 1];
    out[3 * i + 2] = in[3 * k + 2];
  }
}

void mirror_pose(const Mat3* R, Mat3* out) {
  for (int j = 0; j < body::kNumJoints; ++j) out[j] = kS * R[body::mirror_joint(j)] * kS;
}

void mirror_vectors(const Vec3* v, Vec3* out) {
  for (int j = 0; j < body::kNumJoints; ++j) out[j] = kS * v[body::mirror_joint(j)];
}

void mirror_output(const nn::EstimatorOutput& in, nn::EstimatorOutput& out) {
  mirror_pose(in.R_local.data(), out.R_local.data());
  mirror_vectors(in.joints_r.data(), out.joints_r.data());
  mirror_vectors(in.vel_w.data(), out.vel_w.data());
  out.contact = {in.contact[1], in.contact[0]};
}

void average_pose_into(nn::EstimatorOutput& a, const nn::EstimatorOutput& b) {
  for (int j = 0; j < body::kNumJoints; ++j) {
    const auto u = size_t(j);
    const Quat qa(a.R_local[u]);
    Quat qb(b.R_local[u]);
    if (qa.dot(qb) < 0) qb.coeffs() = -qb.coeffs();
    a.R_local[u] = Quat(qa.coeffs() + qb.coeffs()).normalized().toRotationMatrix();
    a.joints_r[u] = 0.5 * (a.joints_r[u] + b.joints_r[u]);
  }
  for (int k = 0; k < 2; ++k)
    a.contact[size_t(k)] = 0.5 * (a.contact[size_t(k)] + b.contact[size_t(k)]);
}

}  // namespace psp::pipeline
