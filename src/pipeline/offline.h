// The tracker over a whole recording (what `psp track` and `psp demo` do), with per-frame latency
// (scoring against the ground truth a recording carries: eval::score_recording).
#pragma once

#include <optional>
#include <vector>

#include "body/joint_angles.h"
#include "body/motion.h"
#include "io/imu_recording.h"
#include "io/npz.h"
#include "pipeline/start_pose.h"
#include "pipeline/tracker.h"

namespace psp::pipeline {

struct TrackResult {
  body::Motion motion;                         // on the tracker's body, 60 Hz
  std::vector<std::array<double, 2>> contact;  // per frame: left / right foot contact probability
  std::vector<std::array<Vec3, 2>> grf_w;  // per frame: ground reaction force per foot, N (physics)
  double median_us = 0, p99_us = 0;        // per frame, this thread
  long nonfinite = 0, physics_fallbacks = 0;
};

/// Runs from `start` (pipeline/start_pose.h): automatic = the ground truth's first frame when the
/// recording has one (digest 4.1, at its position), else standing as the first frame shows it,
/// at the origin.
TrackResult track_recording(const TrackerModel& model, const io::ImuRecording& rec,
                            bool progress = true, StartPose start = StartPose::automatic);

/// The result's per-frame extras for io::write_smpl_npz: contact (N x 2), grf (N x 2 x 3), and the
/// analysis (body/joint_angles.h): joints_w (N x 24 x 3, m), hip_flexion_deg and
/// knee_flexion_deg (N x 2, left / right), pelvis_height_m and pelvis_heading_deg (N).
std::vector<io::NpyArray> result_extras(const TrackResult& r);
/// The same with the analysis already computed (body::analyse_motion(r.motion)).
std::vector<io::NpyArray> result_extras(const TrackResult& r, const body::MotionAnalysis& a);

}  // namespace psp::pipeline
