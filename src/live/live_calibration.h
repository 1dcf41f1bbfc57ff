// Calibration while the sensors stream (digest 6.3, the steps of pipeline/calibration.h), as a
// state machine fed with assembled raw frames: (1) the reference sensor (or, for 6-axis sensors,
// all of them held together) still with its axes along the body's: x left, y up, z forward;
// (2) once it has moved away, the subject still in the T-pose (or N-pose). Stillness = every
// watched sensor's new frame within max_motion_deg of the window's mean so far. The
// result must pass the acceptance checks (gravity within max_gravity_deg of M's up for raw
// accelerometers; calibrated acceleration at rest below max_rest_acc), else the phase restarts
// with a message saying why.
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "pipeline/calibration.h"

namespace psp::live {

struct LiveCalibrationParams {
  pipeline::CalibrationParams calib;
  double fps = 60;
  double align_s = 0.5;   // stillness window of the alignment
  double pose_s = 1.0;    // stillness window of the T-pose
  double moved_deg = 10;  // the reference must turn this far from the alignment before step 2
  double max_gravity_deg = 10;
  double max_rest_acc = 1.5;  // m/s^2
  bool validate(std::string* error) const;
};

struct LiveCalibrationState {
  enum Phase { align, wait_move, pose, done } phase = align;
  std::vector<RawImuFrame> frames;  // this phase's frames (reserved at start)
  int window_start = 0;
  std::array<Mat3, kImus> window_sum;  // orientations summed over the window (its mean)
  pipeline::Calibration result;
  Mat3 R_is_align = Mat3::Identity();  // the reference's orientation in the alignment
  int retries = 0;
  std::string last_message;  // the latest prompt or retry reason
};

LiveCalibrationState make_live_calibration(const LiveCalibrationParams& p);
/// The prompt of the current phase (what the user must do now).
std::string live_calibration_prompt(const LiveCalibrationParams& p, const LiveCalibrationState& s);
/// Feeds one frame; true when the phase changed (a new prompt or a retry: see last_message).
bool live_calibration_feed(const LiveCalibrationParams& p, LiveCalibrationState& s,
                           const RawImuFrame& f);

}  // namespace psp::live
