// A synthetic session for the calibration and start-pose tests (issue 15): the wearer stands in
// the N-pose, then walks straight ahead (a procedural gait: hips and knees in a 1.1 s cycle with
// a 60 % stance, arms swinging against the legs), as raw sensors under a known world frame and
// known mountings. Kinematic only: the accelerations are the sites' (synth/imu_sim.h).
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "body/body_tables.h"
#include "body/motion.h"
#include "body/skeleton.h"
#include "pipeline/calibration.h"
#include "synth/imu_sim.h"

namespace psp::test {

struct GaitParams {
  double stand_s = 2, walk_s = 6, stand_after_s = 0;  // standing, walking, standing again
  double heading = 0;                                 // walking direction about y, rad
  double speed = 1.1;                                 // m/s
  double arm_down = 1;                                // 1: N-pose arms (down), 0: T-pose arms
  double stand_heading = NAN;  // facing while standing (NaN: the walking direction), turned
                               // into the walk's heading over its first second
  double stand_knee_deg = 0;   // knee flexion and hip flexion (half) while first standing
};

/// The motion on the template body at 60 Hz.
inline body::Motion npose_then_walk(const GaitParams& g) {
  constexpr double kDeg = M_PI / 180, kCycle = 1.1;
  body::Motion m;
  m.shape = body::template_body();
  const int n = int(std::lround((g.stand_s + g.walk_s + g.stand_after_s) * 60));
  m.resize(n);
  Vec3 pos = m.shape.offsets[0];
  const Vec3 fwd(std::sin(g.heading), 0, std::cos(g.heading));
  for (int t = 0; t < n; ++t) {
    const double time = t / 60.0, w = time - g.stand_s;
    // the gait ramps in over 1 s and out over the last 1 s of the walk
    const double a = std::clamp(std::min(w, g.walk_s - w), 0.0, 1.0);
    const double p = std::max(0.0, w) / kCycle;
    Mat3* R = m.frame(t);
    const double h0 = std::isnan(g.stand_heading) ? g.heading : g.stand_heading;
    const double turn = std::clamp(w, 0.0, 1.0);
    // pelvic rotation and list in the walk, a slight sway while standing (no real segment is
    // ever perfectly still: psp import refuses flat channels)
    const double sway = 0.4 * kDeg * std::sin(2 * M_PI * 0.3 * time);
    R[0] = axis_rotation(1, h0 + (g.heading - h0) * (0.5 - 0.5 * std::cos(M_PI * turn))) *
           axis_rotation(1, a * 5 * kDeg * std::sin(2 * M_PI * p) + sway) *
           axis_rotation(2, a * 3 * kDeg * std::cos(2 * M_PI * p) + sway);
    R[body::kNeck] = axis_rotation(0, a * 3 * kDeg * std::sin(4 * M_PI * p) + sway);
    const double crouch = w < 0 ? g.stand_knee_deg * kDeg : 0;
    for (int leg = 0; leg < 2; ++leg) {
      const double u = std::fmod(p + 0.5 * leg, 1.0);
      const double hip =
          u < 0.6 ? 5 + 15 * std::cos(M_PI * u / 0.6) : 5 - 15 * std::cos(M_PI * (u - 0.6) / 0.4);
      const double knee = 5 + (u < 0.6 ? 0 : 55 * std::sin(M_PI * (u - 0.6) / 0.4));
      R[body::kLHip + leg] = axis_rotation(0, -a * hip * kDeg - crouch / 2);
      R[body::kLKnee + leg] = axis_rotation(0, a * knee * kDeg + crouch);
      const double swing = -a * 15 * kDeg * std::sin(2 * M_PI * (p + 0.5 * leg));
      const Mat3 down = axis_rotation(2, (leg ? 1 : -1) * g.arm_down * M_PI / 2);
      R[body::kLShoulder + leg] = axis_rotation(0, swing) * down;
    }
    pos += fwd * (a * g.speed / 60);
    m.root_w[size_t(t)] = pos + Vec3(0, 0.02 * a * std::cos(4 * M_PI * p), 0);
  }
  return m;
}

/// What raw sensors with calibration `truth` read (0.3 deg orientation noise, 0.01 rad/s gyro
/// noise); the calibrated frames in `calibrated` if given.
inline std::vector<RawImuFrame> raw_session(const body::Motion& m,
                                            const pipeline::Calibration& truth, std::mt19937& rng,
                                            std::vector<ImuFrame>* calibrated = nullptr) {
  const synth::ImuFrames f =
      synth::simulate_clean(m, body::embedded_tables().template_body.imu_offsets);
  std::normal_distribution<double> n(0, 1);
  std::vector<RawImuFrame> raw;
  for (int t = 0; t < f.n_frames(); ++t) {
    ImuFrame c{f.R_mb[size_t(t)], f.acc_m[size_t(t)], f.gyro_m[size_t(t)]};
    RawImuFrame r = pipeline::raw_from_calibrated(truth, c);
    for (int i = 0; i < kImus; ++i) {
      r.R_is[size_t(i)] =
          r.R_is[size_t(i)] * so3_exp(Vec3(n(rng), n(rng), n(rng)) * 0.3 * M_PI / 180);
      r.gyro_s[size_t(i)] += Vec3(n(rng), n(rng), n(rng)) * 0.01;
    }
    raw.push_back(r);
    if (calibrated) calibrated->push_back(c);
  }
  return raw;
}

/// A world frame I with z up (as x-io's and many vendors' NWU / ENU) and a random heading.
inline Mat3 z_up_world(double yaw) {
  return axis_rotation(1, yaw) * axis_rotation(0, -M_PI / 2);  // R_MI: I's z -> M's y
}

}  // namespace psp::test
