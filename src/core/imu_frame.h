// The six body-worn sensors and one frame of their data, as every layer sees them (issue 17: one
// IMU frame type and one sensor list). Conventions in core/rotation.h.
#pragma once

#include <array>
#include <cstdint>

#include "core/rotation.h"

namespace psp {

/// Sensor order (digest section 0): left forearm, right forearm, left lower leg, right lower leg,
/// head, pelvis. The pelvis sensor is the root.
constexpr int kImus = 6;
constexpr int kRootImu = 5;
constexpr int kLeftLowerLegImu = 2;  // the right one follows it
inline constexpr std::array<const char*, kImus> kImuNames = {
    "left_forearm", "right_forearm", "left_lower_leg", "right_lower_leg", "head", "pelvis"};

/// What a sensor's acceleration field holds (the native protocol's flag bits 0-1, docs/live.md).
enum class AccKind : std::uint8_t {
  specific_force_s = 0,  // accelerometer reading in the sensor frame S, +g upward at rest
  free_i = 1,            // gravity-free acceleration in the sensor's global frame I (Xsens, Noitom)
  free_s = 2,            // gravity-free acceleration in S (SlimeVR's linear acceleration)
};

/// One calibrated IMU frame in the global frame M (what a calibrated sensor set delivers; what the
/// networks read).
struct ImuFrame {
  std::array<Mat3, kImus> R_mb;    // bone orientation R_MB
  std::array<Vec3, kImus> acc_m;   // free acceleration, m/s^2
  std::array<Vec3, kImus> gyro_m;  // angular velocity, rad/s
};

/// Whether sensor i's sample (orientation, acceleration, angular velocity) is finite.
inline bool sample_finite(const ImuFrame& f, int i) {
  return f.R_mb[size_t(i)].allFinite() && f.acc_m[size_t(i)].allFinite() &&
         f.gyro_m[size_t(i)].allFinite();
}
/// Whether every sensor's sample is.
inline bool frame_finite(const ImuFrame& f) {
  for (int i = 0; i < kImus; ++i)
    if (!sample_finite(f, i)) return false;
  return true;
}

/// What raw sensors deliver: orientation in the sensor's own inertial frame I (shared by all
/// sensors, as with a magnetometer), acceleration (as acc_kind says) and angular velocity in the
/// sensor frame S. pipeline/calibration.h maps it to an ImuFrame.
struct RawImuFrame {
  std::array<Mat3, kImus> R_is;
  std::array<Vec3, kImus> acc_s;   // m/s^2, specific force in S unless acc_kind says otherwise
  std::array<Vec3, kImus> gyro_s;  // rad/s
  std::array<AccKind, kImus> acc_kind{};
};

}  // namespace psp
