#include "synth/eskf.h"

#include <Eigen/Dense>
#include <cmath>

namespace psp::synth {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat36 = Eigen::Matrix<double, 3, 6>;

bool EskfParams::validate(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(gyro_noise > 0 && gyro_bias_walk >= 0 && acc_noise > 0 && mag_noise > 0))
    return fail("noises must be positive");
  if (!(gravity > 9 && gravity < 10.5)) return fail("gravity must be in (9, 10.5) m/s^2");
  if (!(acc_gate > 0 && mag_gate > 0 && mag_dip_gate_deg > 0))
    return fail("gates must be positive");
  return true;
}

void eskf_init(const EskfParams& p, EskfState& s, const Vec3& acc_s, const Vec3& mag_s) {
  // static: the specific force points up; the horizontal part of the field is north (x)
  const Vec3 up = acc_s.normalized();
  Vec3 north = mag_s - mag_s.dot(up) * up;
  if (!(north.norm() > 1e-9) || !up.allFinite()) north = up.unitOrthogonal();
  north.normalize();
  Mat3 R_sw;  // columns: the world axes in sensor coordinates
  R_sw << north, up, north.cross(up);
  s.q_ws = quat_from_matrix(R_sw.transpose());
  s.gyro_bias.setZero();
  s.P.setZero();
  s.P.topLeftCorner<3, 3>() = Mat3::Identity() * std::pow(0.05, 2);
  s.P.bottomRightCorner<3, 3>() = Mat3::Identity() * std::pow(p.initial_bias_sigma, 2);
  s.mag_norm = mag_s.norm();
  s.mag_ref_w = s.mag_norm > 0 ? Vec3(s.q_ws * mag_s / s.mag_norm) : Vec3::UnitX();
  s.initialized = true;
}

namespace {

// one direction measurement: z (unit, sensor) against the world direction u (unit)
void correct(EskfState& s, const Vec3& z, const Vec3& u, double sigma) {
  const Mat3 R_ws = s.q_ws.toRotationMatrix();
  const Vec3 h = R_ws.transpose() * u;  // predicted direction in the sensor frame
  Mat36 H = Mat36::Zero();
  H.leftCols<3>() = skew(h);  // (R Exp(dtheta))^T u ~ h + [h]x dtheta
  const Mat3 S = H * s.P * H.transpose() + Mat3::Identity() * sigma * sigma;
  const Eigen::Matrix<double, 6, 3> K = s.P * H.transpose() * S.inverse();
  const Eigen::Matrix<double, 6, 1> dx = K * (z - h);
  s.q_ws = (s.q_ws * quat_from_rotvec(dx.head<3>())).normalized();
  s.gyro_bias += dx.tail<3>();
  const Mat6 I_KH = Mat6::Identity() - K * H;
  s.P = I_KH * s.P * I_KH.transpose() +
        K * (Mat3::Identity() * sigma * sigma) * K.transpose();  // Joseph
}

}  // namespace

void eskf_step(const EskfParams& p, EskfState& s, const Vec3& gyro_s, const Vec3& acc_s,
               const Vec3* mag_s, double dt) {
  if (!s.initialized) {
    if (mag_s)
      eskf_init(p, s, acc_s, *mag_s);
    else
      eskf_init(p, s, acc_s, acc_s.unitOrthogonal());
    return;
  }
  ++s.steps;
  // predict: integrate the bias-corrected rate; propagate the error covariance
  const Vec3 w = (gyro_s - s.gyro_bias) * dt;
  s.q_ws = (s.q_ws * quat_from_rotvec(w)).normalized();
  Mat6 F = Mat6::Identity();
  F.topLeftCorner<3, 3>() = so3_exp(-w);
  F.topRightCorner<3, 3>() = -Mat3::Identity() * dt;
  Mat6 Q = Mat6::Zero();
  Q.topLeftCorner<3, 3>() = Mat3::Identity() * std::pow(p.gyro_noise * dt, 2);
  Q.bottomRightCorner<3, 3>() = Mat3::Identity() * std::pow(p.gyro_bias_walk, 2) * dt;
  s.P = F * s.P * F.transpose() + Q;
  // gravity: only near 1 g, trusted less the further from it
  const double an = acc_s.norm();
  const double dev = std::abs(an / p.gravity - 1);
  if (dev < p.acc_gate && an > 0) {
    const double sigma = p.acc_noise / p.gravity * (1 + p.acc_motion_scale * dev);
    correct(s, acc_s / an, Vec3::UnitY(), sigma);
    ++s.acc_updates;
  }
  // magnetic field: only when its norm and dip look like the start-up field
  if (mag_s && s.mag_norm > 0) {
    const double mn = mag_s->norm();
    const Vec3 up_s = s.q_ws.conjugate() * Vec3::UnitY();
    const double dip = std::asin(std::clamp(mag_s->dot(up_s) / std::max(mn, 1e-12), -1.0, 1.0));
    const double dip_ref = std::asin(std::clamp(s.mag_ref_w.y(), -1.0, 1.0));
    if (std::abs(mn / s.mag_norm - 1) < p.mag_gate &&
        std::abs(dip - dip_ref) < p.mag_dip_gate_deg * M_PI / 180) {
      correct(s, *mag_s / mn, s.mag_ref_w, p.mag_noise);
      ++s.mag_updates;
    }
  }
  // numerical trouble: start again from the sensors, count it
  if (!s.q_ws.coeffs().allFinite() || !s.gyro_bias.allFinite() || !s.P.allFinite()) {
    ++s.resets;
    const long steps = s.steps, au = s.acc_updates, mu = s.mag_updates, r = s.resets;
    eskf_init(p, s, acc_s.allFinite() && acc_s.norm() > 0 ? acc_s : Vec3::UnitY(),
              mag_s && mag_s->allFinite() ? *mag_s : Vec3::UnitX());
    s.steps = steps;
    s.acc_updates = au;
    s.mag_updates = mu;
    s.resets = r;
  }
}

int fuse_orientations(const EskfParams& p, io::SensorStream& s) {
  const bool mag = s.mag.size() == s.t_s.size() && !s.mag.empty();
  s.q.assign(s.t_s.size(), Quat::Identity());
  EskfState st;
  for (size_t i = 0; i < s.t_s.size(); ++i) {
    const bool ok = s.acc[i].allFinite() && s.gyro[i].allFinite() && (!mag || s.mag[i].allFinite());
    if (ok && !st.initialized)
      eskf_init(p, st, s.acc[i], mag ? s.mag[i] : Vec3::UnitX());
    else if (ok)
      eskf_step(p, st, s.gyro[i], s.acc[i], mag ? &s.mag[i] : nullptr, s.t_s[i] - s.t_s[i - 1]);
    s.q[i] = st.q_ws;
  }
  return mag ? 9 : 6;
}

}  // namespace psp::synth
