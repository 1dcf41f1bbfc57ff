// Reading real IMU recordings: x-io x-IMU3 CSV exports (Inertial.csv, Magnetometer.csv,
// Quaternion.csv). Timestamps in microseconds; gyroscope deg/s; accelerometer g; quaternions
// (w, x, y, z) of the vendor's on-board AHRS.
#pragma once

#include <string>
#include <vector>

#include "core/rotation.h"
#include "io/sensor_streams.h"

namespace psp::io {

struct ImuSample {
  double t = 0;   // seconds
  Vec3 gyro_dps;  // deg/s
  Vec3 acc_g;     // g
};

struct XImu3Recording {
  std::string dir;
  std::vector<ImuSample> inertial;
  std::vector<double> mag_t;   // seconds
  std::vector<Vec3> mag;       // arbitrary units
  std::vector<double> quat_t;  // seconds
  std::vector<Quat> quat;      // vendor orientation
};

/// Reads one sensor folder; throws psp::ParseError naming file, line and column.
XImu3Recording read_ximu3(const std::string& dir);

/// The folder as one stream on the inertial clock (acc in g, gyro in deg/s as recorded; the
/// magnetometer interpolated and the vendor orientation slerped onto the inertial times), for
/// psp import.
SensorStream ximu3_stream(const XImu3Recording& r, const std::string& name);

}  // namespace psp::io
