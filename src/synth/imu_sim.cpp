#include "synth/imu_sim.h"

#include <cmath>
#include <random>

#include "body/kinematics.h"
#include "core/error.h"
#include "core/field_check.h"

namespace psp::synth {

using namespace body;

namespace {
const double kK = std::sqrt(M_PI / 8);  // digest 3.3: E|N(0, K^2 s^2 I3)| = s
}

bool ImuSimParams::validate(std::string* error) const {
  return FieldCheck(error)
      .need(acc_smoothing >= 1 && acc_smoothing <= 16, "acc_smoothing", acc_smoothing, "in 1..16")
      .need(std::abs(field_m.norm() - 1) <= 1e-6, "field_m (norm)", field_m.norm(),
            "1 (a unit vector)")
      .ok();
}

bool NoiseParams::validate(std::string* error) const {
  FieldCheck c(error);
  const std::pair<const char*, double> levels[] = {{"pos_offset_sigma", pos_offset_sigma},
                                                   {"pos_walk_sigma", pos_walk_sigma},
                                                   {"rot_offset_sigma", rot_offset_sigma},
                                                   {"rot_walk_sigma", rot_walk_sigma},
                                                   {"acc_white", acc_white},
                                                   {"acc_bias_walk", acc_bias_walk},
                                                   {"gyro_white", gyro_white},
                                                   {"gyro_bias_walk", gyro_bias_walk},
                                                   {"mag_white", mag_white},
                                                   {"mag_bias_walk", mag_bias_walk}};
  for (const auto& [name, v] : levels) c.need(v >= 0 && v < 10, name, v, "in [0, 10)");
  return c.ok();
}

std::vector<Vec3> free_acceleration(const std::vector<Vec3>& p, double fps, int n) {
  const int T = int(p.size());
  std::vector<Vec3> a(p.size(), Vec3::Zero());
  for (int t = 1; t + 1 < T; ++t) {
    const int k = (t >= n && t + n < T) ? n : 1;  // n at the interior, 1 near the ends (digest 3.1)
    a[size_t(t)] = (p[size_t(t - k)] + p[size_t(t + k)] - 2 * p[size_t(t)]) * (fps * fps / (k * k));
  }
  return a;
}

std::vector<Vec3> angular_velocity_s(const std::vector<Mat3>& R, double fps) {
  const int T = int(R.size());
  std::vector<Vec3> w(R.size(), Vec3::Zero());
  for (int t = 0; t < T && T > 1; ++t) {
    const int a = std::max(t - 1, 0), b = std::min(t + 1, T - 1);
    w[size_t(t)] = so3_log(R[size_t(a)].transpose() * R[size_t(b)]) * (fps / (b - a));
  }
  return w;
}

ImuFrames simulate_clean(const Motion& m, const std::array<Vec3, kImus>& offs,
                         const ImuSimParams& p) {
  std::string err;
  if (!p.validate(&err)) throw Error("IMU simulation: " + err);
  const int n = m.n_frames();
  ImuFrames f;
  f.fps = m.fps;
  f.R_mb.resize(size_t(n));
  f.pos_m.resize(size_t(n));
  f.acc_m.resize(size_t(n));
  f.gyro_m.resize(size_t(n));
  FkFrame fk;
  for (int t = 0; t < n; ++t) {
    forward_kinematics(m.shape, m.frame(t), m.root_w[size_t(t)], fk);
    for (int k = 0; k < kImus; ++k) {
      const int j = kImuJoints[size_t(k)];
      f.R_mb[size_t(t)][size_t(k)] = fk.R_wj[size_t(j)];
      f.pos_m[size_t(t)][size_t(k)] = fk.p_wj[size_t(j)] + fk.R_wj[size_t(j)] * offs[size_t(k)];
    }
  }
  std::vector<Vec3> track(static_cast<size_t>(n));
  std::vector<Mat3> rot(static_cast<size_t>(n));
  for (int k = 0; k < kImus; ++k) {
    for (int t = 0; t < n; ++t) {
      track[size_t(t)] = f.pos_m[size_t(t)][size_t(k)];
      rot[size_t(t)] = f.R_mb[size_t(t)][size_t(k)];
    }
    const auto a = free_acceleration(track, m.fps, p.acc_smoothing);
    const auto w = angular_velocity_s(rot, m.fps);
    for (int t = 0; t < n; ++t) {
      f.acc_m[size_t(t)][size_t(k)] = a[size_t(t)];
      f.gyro_m[size_t(t)][size_t(k)] = rot[size_t(t)] * w[size_t(t)];
    }
  }
  return f;
}

ImuFrames simulate_realistic(const Motion& m, const std::array<Vec3, kImus>& offs,
                             std::uint64_t seed, const NoiseParams& nz, const ImuSimParams& p,
                             const EskfParams& eskf, long* resets) {
  std::string err;
  if (!nz.validate(&err)) throw Error("IMU noise: " + err);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  auto gauss3 = [&](double s) -> Vec3 {
    return Vec3(g(rng), g(rng), g(rng)) * s;
  };  // Vec3, not an expression
  const int n = m.n_frames();
  const double dt = 1.0 / m.fps, sq = std::sqrt(dt);
  const Vec3 grav = -kGravity_w;  // (0, 9.81, 0): a static sensor measures +g
  // site offsets and calibration errors: constant + random walk (digest 3.3)
  ImuFrames truth = simulate_clean(m, offs, p);
  ImuFrames out = truth;
  long total_resets = 0;
  for (int k = 0; k < kImus; ++k) {
    // a uniformly random mounting: a normalised 4-D Gaussian is uniform on the quaternion sphere
    const Mat3 R_bs = Quat(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    Vec3 dp = gauss3(nz.pos_offset_sigma * kK);
    Vec3 drot = gauss3(nz.rot_offset_sigma * kK);
    std::vector<Vec3> track(static_cast<size_t>(n));
    std::vector<Mat3> R_ms(static_cast<size_t>(n)), R_err(static_cast<size_t>(n));
    for (int t = 0; t < n; ++t) {
      dp += gauss3(nz.pos_walk_sigma * kK * sq);
      drot += gauss3(nz.rot_walk_sigma * kK * sq);
      const Mat3& R_mb = truth.R_mb[size_t(t)][size_t(k)];
      track[size_t(t)] = truth.pos_m[size_t(t)][size_t(k)] + R_mb * dp;
      R_err[size_t(t)] = so3_exp(drot);
      R_ms[size_t(t)] = R_mb * R_bs * R_err[size_t(t)];
    }
    const auto a_w = free_acceleration(track, m.fps, p.acc_smoothing);
    const auto w_s = angular_velocity_s(R_ms, m.fps);
    Vec3 ba = gauss3(0), bg = gauss3(0), bm = gauss3(0);
    EskfState st;
    for (int t = 0; t < n; ++t) {
      ba += gauss3(nz.acc_bias_walk * sq);
      bg += gauss3(nz.gyro_bias_walk * sq);
      bm += gauss3(nz.mag_bias_walk * sq);
      const Mat3& R = R_ms[size_t(t)];
      const Vec3 acc_s = specific_force_s(R, a_w[size_t(t)]) + ba + gauss3(nz.acc_white);
      const Vec3 gyr_s = w_s[size_t(t)] + bg + gauss3(nz.gyro_white);
      const Vec3 mag_s = R.transpose() * p.field_m + bm + gauss3(nz.mag_white);
      if (!st.initialized) {  // started from the true orientation (digest 3.3)
        eskf_init(eskf, st, acc_s, mag_s);
        st.q_ws = quat_from_matrix(R);
        st.mag_ref_w = p.field_m;
      } else {
        eskf_step(eskf, st, gyr_s, acc_s, &mag_s, dt);
      }
      const Mat3 R_sim = st.q_ws.toRotationMatrix();
      // T-pose calibration: the true mounting is removed, its error and the filter's remain
      out.R_mb[size_t(t)][size_t(k)] = R_sim * R_bs.transpose();
      out.acc_m[size_t(t)][size_t(k)] = R_sim * acc_s - grav;
      out.gyro_m[size_t(t)][size_t(k)] = R_sim * gyr_s;
      out.pos_m[size_t(t)][size_t(k)] = track[size_t(t)];
    }
    total_resets += st.resets;
  }
  if (resets) *resets = total_resets;
  return out;
}

}  // namespace psp::synth
