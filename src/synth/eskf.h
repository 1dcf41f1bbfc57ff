// An orientation filter for one IMU: error-state Kalman filter on (orientation, gyro bias), with
// accelerometer (gravity direction) and magnetometer (field direction) corrections. After Sola's
// ESKF; design and noise defaults from digest section 3.3 (PNP's ESKF, GlobalPose's constants).
//
// Frames: S = sensor, W = the filter's world: y up (against gravity), x along the horizontal
// magnetic field at start-up, z = x cross y. R_WS maps sensor vectors into W. The error is local:
// R = R_nominal * Exp(dtheta).
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/rotation.h"
#include "io/sensor_streams.h"

namespace psp::synth {

struct EskfParams {
  // Sensor noise as in digest 3.3 (GlobalPose/PNP: wn = 5e-3, ww = 1e-5). The gravity and field
  // pseudo-measurements are trusted much less than the sensors' white noise (an = 5e-2, mn = 5e-3
  // there): while a limb moves, the accelerometer also feels ~1 m/s^2 of linear acceleration, and
  // indoor fields are disturbed. The values below were chosen on the x-IMU3 recording
  // (docs/synth.md: mean 1.8 deg against the vendor AHRS; the digest's values give 17 deg).
  double gyro_noise = 5e-3;        // rad/s, white, per sample
  double gyro_bias_walk = 1e-5;    // rad/s per sqrt(s)
  double acc_noise = 1.0;          // m/s^2 on the gravity direction (sensor noise + body motion)
  double mag_noise = 0.5;          // on the unit field direction
  double gravity = 9.81;           // m/s^2
  double acc_gate = 0.15;          // use the accelerometer only when | |a| / g - 1 | < gate
  double acc_motion_scale = 20.0;  // inflate its noise with the distance from g (dynamic motion)
  double mag_gate = 0.2;  // use the magnetometer only when its norm is within 20 % of start-up
  double mag_dip_gate_deg = 10.0;     // ... and its dip angle within 10 degrees of start-up
  double initial_bias_sigma = 0.002;  // rad/s: calibrated MEMS gyros start within ~0.1 deg/s
  bool validate(std::string* error) const;
};

/// Per-sensor filter state (allocation-free to step).
struct EskfState {
  Quat q_ws = Quat::Identity();   // orientation, sensor -> world
  Vec3 gyro_bias = Vec3::Zero();  // rad/s, sensor frame
  Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Identity();  // [dtheta, dbias]
  Vec3 mag_ref_w = Vec3::UnitX();  // unit field direction in W (with its dip)
  double mag_norm = 0;             // field norm at start-up (sensor units)
  bool initialized = false;
  long steps = 0, acc_updates = 0, mag_updates = 0, resets = 0;
};

/// Initialises from a static accelerometer (specific force, m/s^2) and magnetometer sample.
void eskf_init(const EskfParams& p, EskfState& s, const Vec3& acc_s, const Vec3& mag_s);

/// One step: predict with the gyro (rad/s) over dt seconds, then correct with the accelerometer
/// and (if mag_s is given) the magnetometer. Never throws; numerical trouble resets the filter
/// from the current accelerometer/magnetometer and counts it.
void eskf_step(const EskfParams& p, EskfState& s, const Vec3& gyro_s, const Vec3& acc_s,
               const Vec3* mag_s, double dt);

/// Orientations for a stream that has none (issue 15: psp import): the filter over its samples at
/// their own rate, 9-axis when the stream has a magnetometer, else 6-axis (heading from the
/// sensor's x axis at start, drifting slowly). Needs SI units (io::to_si). A sample with a
/// non-finite value keeps the last orientation. Fills s.q (R_WS); returns the axes used (6 or 9).
int fuse_orientations(const EskfParams& p, io::SensorStream& s);

}  // namespace psp::synth
