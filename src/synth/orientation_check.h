// The orientation filter against a vendor's on-board AHRS on a real recording.
#pragma once

#include "io/imu_csv.h"
#include "synth/eskf.h"

namespace psp::synth {

struct VendorComparison {
  int samples = 0;  // compared (after the warm-up)
  double mean_deg = 0, max_deg = 0, p95_deg = 0;
  Mat3 R_vendor_ours = Mat3::Identity();  // the constant world alignment found (chordal mean)
  long acc_updates = 0, mag_updates = 0, resets = 0;
};

/// Runs the ESKF over the recording (gyro + accelerometer + magnetometer, each at its own rate)
/// and compares its orientation with the vendor's after aligning the two world frames.
VendorComparison compare_with_vendor(const io::XImu3Recording& rec, const EskfParams& params = {},
                                     double warmup_s = 2.0);

}  // namespace psp::synth
