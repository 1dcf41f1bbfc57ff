// Simulated IMU signals at the six sites of a body (digest section 3).
//
// Clean: the sensor frame is the bone frame (R_MS = R_MB of joints 18, 19, 4, 5, 15, 0), the site
// rides on its bone, free acceleration is the second difference of the site position with n = 4 at
// the ends n = 1 (digest 3.1), angular velocity the central difference of the orientation, the
// field m_S = R_MS^T m_M.
// Realistic (digest 3.3, PNP's "IMU synthesis by simulation"): a random mounting rotation R_BS per
// sensor, position and rotation offsets (constant + random walk), white noise and bias random
// walks on the raw accelerometer, gyroscope and magnetometer, orientations from the ESKF run on the
// raw signals, then a simulated T-pose calibration that removes the true mounting, so the outputs
// (R_MB, a_M, w_M) are what a calibrated real sensor set delivers.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/imu_sites.h"
#include "body/motion.h"
#include "synth/eskf.h"

namespace psp::synth {

struct ImuSimParams {
  int acc_smoothing = 4;  // n of the second difference (digest 3.1: n = 4 matches real sensors)
  Vec3 field_m =
      Vec3(0.5, -0.8660254037844386, 0);  // unit magnetic field in M: north +x, 60 deg dip
  bool validate(std::string* error) const;
};

/// Calibrated signals per frame and sensor: what the networks take.
struct ImuFrames {
  double fps = 60;
  std::vector<std::array<Mat3, kImus>> R_mb;    // bone orientation in M (n x 6 x 3 x 3)
  std::vector<std::array<Vec3, kImus>> acc_m;   // free acceleration in M, m/s^2 (n x 6 x 3)
  std::vector<std::array<Vec3, kImus>> gyro_m;  // angular velocity in M, rad/s (n x 6 x 3)
  std::vector<std::array<Vec3, kImus>> pos_m;   // site positions in M, m (n x 6 x 3)
  int n_frames() const { return int(R_mb.size()); }
};

/// Clean signals of a motion on its body, with the sites given as offsets in their joint frames.
ImuFrames simulate_clean(const body::Motion& m, const std::array<Vec3, kImus>& site_offsets,
                         const ImuSimParams& params = {});

struct NoiseParams {
  // digest 3.3 nominal values (GlobalPose imu_synthesis.py), K = sqrt(pi/8)
  double pos_offset_sigma = 1e-2;  // m, constant site offset (x K)
  double pos_walk_sigma = 1e-3;    // m per sqrt(s) (x K)
  double rot_offset_sigma = 0.1;   // rad, constant calibration error (x K)
  double rot_walk_sigma = 1e-2;    // rad per sqrt(s) (x K)
  double acc_white = 0.05;         // m/s^2
  double acc_bias_walk = 1e-4;     // m/s^2 per sqrt(s)
  double gyro_white = 0.005;       // rad/s
  double gyro_bias_walk = 1e-5;    // rad/s per sqrt(s)
  double mag_white = 0.005;
  double mag_bias_walk = 1e-5;
  bool validate(std::string* error) const;
};

/// The realistic variant: raw signals with mounting, offsets and noise, ESKF orientations, T-pose
/// calibration. Deterministic for a seed. `filter_resets` (optional) counts ESKF resets.
ImuFrames simulate_realistic(const body::Motion& m, const std::array<Vec3, kImus>& site_offsets,
                             std::uint64_t seed, const NoiseParams& noise = {},
                             const ImuSimParams& params = {}, const EskfParams& eskf = {},
                             long* filter_resets = nullptr);

/// Free acceleration by the second difference with smoothing n (digest 3.1), for a position track.
std::vector<Vec3> free_acceleration(const std::vector<Vec3>& p, double fps, int n);
/// Specific force in the sensor frame: what an accelerometer measures, R_MS^T (a_free - g).
inline Vec3 specific_force_s(const Mat3& R_ms, const Vec3& a_free_m) {
  return R_ms.transpose() * (a_free_m - kGravity_w);
}
/// Angular velocity in the sensor frame, vee(R^T dR/dt), by central differences.
std::vector<Vec3> angular_velocity_s(const std::vector<Mat3>& R_ws, double fps);

}  // namespace psp::synth
