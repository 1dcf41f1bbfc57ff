// The pose a tracked stream starts from (issue 15: recordings start standing, not in a T-pose).
// The estimator's recurrent state and the physics body are initialised from it
// (pipeline::tracker_reset), so a wrong start shows for the first second or so.
#pragma once

#include <array>
#include <string>

#include "body/skeleton.h"
#include "core/imu_frame.h"

namespace psp::pipeline {

enum class StartPose {
  automatic,     // the recording's ground truth when it has one, else standing
  ground_truth,  // the ground truth's first frame (an error without one)
  tpose,         // every joint at rest, arms out
  npose,         // arms down along the body
  standing,      // as the first frame's sensors show it: pelvis and head from theirs, arms from
                 // the forearm sensors, legs straight (a missing sensor: the N-pose's)
};
StartPose parse_start_pose(const std::string& name);  // auto, gt, tpose, npose, standing
const char* start_pose_name(StartPose s);

using LocalPose = std::array<Mat3, body::kNumJoints>;  // R_parent,joint per joint

/// The N-pose: the shoulders turned 90 deg about z (calibration_pose_bone's forearms), the rest
/// at rest.
LocalPose npose();
/// Standing as a calibrated frame shows it (StartPose::standing).
LocalPose standing_pose(const ImuFrame& first);
/// The local pose for `s` (not automatic / ground_truth: those need the recording).
LocalPose start_pose(StartPose s, const ImuFrame& first);

}  // namespace psp::pipeline
