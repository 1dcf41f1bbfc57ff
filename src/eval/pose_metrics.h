// The sparse-IMU pose metrics exactly as PIP / PNP code them (digest 4.1): ignored joints (root
// included) set to identity local rotation in prediction and ground truth, FK on one body, then
//   SIP error: mean global angle error of L/R hip and shoulder (joints 1, 2, 16, 17), degrees;
//   angular error: mean global angle error over all 24 joints, degrees;
//   joint error: mean joint distance over all 24 joints, root aligned, cm;
//   jitter: mean third-difference norm of the predicted joints x fps^3, km/s^3.
// One PoseErrors per sequence; sequences are averaged unweighted (mean_errors).
#pragma once

#include <array>
#include <vector>

#include "body/body_model.h"
#include "body/skeleton.h"
#include "core/rotation.h"

namespace psp::eval {

using Pose = std::array<Mat3, body::kNumJoints>;  // local rotations

struct PoseErrors {
  double sip_deg = 0, angle_deg = 0, joint_cm = 0, jitter_kms3 = 0, gt_jitter_kms3 = 0;
  double vertex_cm = -1;  // mean skinned-mesh vertex error (digest 4.1); < 0 when not computed
  long frames = 0;
};

/// Errors of one sequence (pred and gt the same length, at least 1 frame) on `body`.
PoseErrors pose_errors(const body::BodyShape& body, const std::vector<Pose>& pred,
                       const std::vector<Pose>& gt, double fps);
/// Mean vertex distance of the skinned body mesh, ignored joints and root as in pose_errors, cm.
double vertex_error_cm(const body::BodyModel& body, const std::vector<Pose>& pred,
                       const std::vector<Pose>& gt);

/// Unweighted mean over sequences (digest 4.1 aggregation); frames summed.
PoseErrors mean_errors(const std::vector<PoseErrors>& per_sequence);

}  // namespace psp::eval
