// Calibrating raw sensors into the model frame M (digest 6.3): world alignment R_MI from a
// reference sensor held with known axes (one R_MI for all: sensors with a magnetometer) or from all
// sensors held together (one per sensor: 6-axis sensors such as SlimeVR's), sensor-to-bone offsets
// R_SB from a T-pose, then per frame and sensor
//   R_MB = R_MI R_IS R_SB,   a_M = R_MI R_IS a_S - g_up,   w_M = R_MI R_IS w_S
// (a_S the accelerometer's specific force, which reads +g upward at rest; g_up = (0, 9.81, 0)).
// A heading reset later re-aligns each sensor's R_MI about the vertical (6-axis yaw drift).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/imu_frame.h"
#include "io/imu_recording.h"

namespace psp::pipeline {

// RawImuFrame (what raw sensors deliver) and ImuFrame: core/imu_frame.h

struct CalibrationParams {
  int reference = kRootImu;         // the sensor held with known axes during the alignment
  Mat3 R_m_ref = Mat3::Identity();  // its orientation in M then (identity: x left, y up, z forward)
  // stillness: the 95th percentile of every sensor's deviation from its mean over a segment (issue
  // 15: a real person standing moved a forearm by up to 7 deg; a sensor that turns during the
  // segment is still refused: 17 deg for 2/3 of it reads 11 deg)
  double max_motion_deg = 8;
  bool npose = false;       // the second segment is an N-pose (arms down), not a T-pose
  bool per_sensor = false;  // all sensors held together with R_m_ref during the alignment
  bool validate(std::string* error) const;
};

struct Calibration {
  Calibration() {
    R_mi.fill(Mat3::Identity()), R_sb.fill(Mat3::Identity());
  }                              // identity: already in M
  std::array<Mat3, kImus> R_mi;  // per sensor (all equal after a reference-sensor alignment)
  std::array<Mat3, kImus> R_sb;
  double motion_deg = 0;  // the largest 95th-percentile deviation from the mean in the segments
};

/// How still one sensor was over a segment: deviations from its mean orientation, degrees.
struct Stillness {
  double p95_deg = 0, max_deg = 0;
};
/// The chordal mean of a sensor's R_IS over frames [b, e), and how still it was.
Mat3 mean_orientation(const std::vector<RawImuFrame>& frames, int sensor, int b, int e,
                      Stillness* still = nullptr);

/// Frames [a0, a1) are the alignment (reference sensor held still with known axes), [t0, t1) the
/// T-pose (every bone frame aligned with M). Throws psp::Error with a retry message if a segment is
/// empty or not still.
Calibration calibrate(const std::vector<RawImuFrame>& frames, int a0, int a1, int t0, int t1,
                      const CalibrationParams& params = {});

/// The two steps apart (what calibrate() does in turn; the live calibration runs them as the
/// user gets there): R_MI from the alignment segment, then R_SB from the pose segment.
void align_world(Calibration& c, const std::vector<RawImuFrame>& frames, int a0, int a1,
                 const CalibrationParams& params);
void calibrate_offsets(Calibration& c, const std::vector<RawImuFrame>& frames, int t0, int t1,
                       const CalibrationParams& params);

/// The bone orientations R_MB of the calibration pose (digest 6.3: T-pose all identity; N-pose the
/// forearms rotated 90 deg about z, left [[0,1,0],[-1,0,0],[0,0,1]], right its mirror).
Mat3 calibration_pose_bone(int sensor, bool npose);

/// Re-aligns each sensor's R_MI about M's vertical so that frame f reads the calibration pose
/// (T-pose, or N-pose) exactly in heading; returns the largest correction, degrees.
double heading_reset(Calibration& c, const RawImuFrame& f, bool npose);

/// One raw frame in M.
ImuFrame apply_calibration(const Calibration& c, const RawImuFrame& f);

/// The inverse, for tests and simulations: what raw sensors with this calibration would read.
RawImuFrame raw_from_calibrated(const Calibration& c, const ImuFrame& f);

/// A raw recording's frames (io::ImuRecording keeps the stored quantities as they are).
std::vector<RawImuFrame> raw_frames(const io::ImuRecording& raw);
/// Maps a raw recording into M in place (calibrated = true afterwards); throws if it is calibrated.
void calibrate_recording(const Calibration& c, io::ImuRecording& rec);

/// What psp track and psp shape read: a recording, mapped into M with `calibration_path` when it
/// holds raw sensors; psp::Error naming the file when a calibration is given for a calibrated one
/// or missing for a raw one.
io::ImuRecording read_calibrated_recording(const std::string& path,
                                           const std::string& calibration_path);

void save_calibration(const std::string& path, const Calibration& c);
Calibration load_calibration(const std::string& path);

}  // namespace psp::pipeline
