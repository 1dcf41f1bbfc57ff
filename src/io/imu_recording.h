// The IMU recording format that `psp track` reads (docs/recording.md): six sensors, calibrated
// into the model frame M (x left, y up, z forward; digest 6.3), 60 Hz, per frame and sensor an
// orientation quaternion R_MB (w, x, y, z), free acceleration in M (m/s^2) and angular velocity
// in M (rad/s). Sensor order and names: left_forearm, right_forearm, left_lower_leg,
// right_lower_leg, head, pelvis.
//   npz: fps (1), ori (N x 6 x 4), acc (N x 6 x 3), gyro (N x 6 x 3), float32 or float64;
//        optional ground truth gt_pose (N x 24 x 3 axis-angle) and gt_trans (N x 3), and the
//        wearer: height_m, age (years; < 0 = unknown), sex (uint8 'm' / 'f').
//   CSV: header "time,sensor,qw,qx,qy,qz,ax,ay,az,gx,gy,gz", one row per sensor and frame, the six
//        rows of a frame share its time (s).
// NaN samples are kept (the tracker holds and counts them); everything else that is wrong is a
// psp::Error naming the file, line (CSV) and field.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "body/skeleton.h"
#include "body/user_body.h"
#include "core/imu_frame.h"

namespace psp::io {

struct ImuRecording {
  double fps = 60;
  std::vector<ImuFrame> frames;
  std::vector<std::array<Mat3, body::kNumJoints>> gt_pose;  // optional (empty)
  std::vector<Vec3> gt_trans;                               // optional (empty)
  long nan_samples = 0;           // sensor samples with a non-finite value
  double height_m = 0, age = -1;  // the wearer, when recorded (0 / -1: unknown)
  bool calibrated = true;  // npz key `calibrated` = 0: raw sensors (ori = R_IS, acc = specific
                           // force a_S, gyro = w_S, sensor frame); `psp calibrate` maps them into M
  char sex = 0;
};

/// Reads .npz or .csv (by extension). Rates other than 60 Hz (within 2 %) are refused.
ImuRecording read_imu_recording(const std::string& path);
void write_imu_recording_npz(const std::string& path, const ImuRecording& r);
void write_imu_recording_csv(const std::string& path, const ImuRecording& r);
/// The wearer the recording names (height, age, sex; sex m when not recorded), if any.
std::optional<body::BodySpec> recorded_wearer(const ImuRecording& r);

}  // namespace psp::io
