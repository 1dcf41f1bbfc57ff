// One sensor sample as any live source delivers it (native UDP, SlimeVR, replay), before the
// sample is assigned to a body site and calibrated (pipeline/calibration.h, digest 6.3).
#pragma once

#include <cstdint>

#include "core/imu_frame.h"
#include "core/rotation.h"

namespace psp::live {

struct SensorSample {
  int device = -1;            // the source's device index (SensorSource::device_name)
  double t_s = 0;             // sample time on the sender's clock, s (arrival time if none is sent)
  double arrival_s = 0;       // receiver steady clock when the datagram arrived, s
  Quat q = Quat::Identity();  // R_IS (raw) or R_MB (calibrated), (w, x, y, z)
  Vec3 acc = Vec3::Zero();    // m/s^2, as acc_kind says (calibrated: free acceleration in M)
  Vec3 gyro = Vec3::Zero();   // rad/s, in S (raw) or M (calibrated); only if has_gyro
  AccKind acc_kind = AccKind::specific_force_s;
  bool has_gyro = true;     // false: derived from successive orientations
  bool calibrated = false;  // already in the model frame M (q = R_MB), no calibration needed
};

/// Seconds on the monotonic clock (the receiver's arrival times and latencies).
double steady_seconds();

}  // namespace psp::live
