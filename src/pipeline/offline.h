// The tracker over a whole recording (what `psp track` and `psp demo` do), with per-frame latency
// (scoring against the ground truth a recording carries: eval::score_recording).
#pragma once

#include <optional>
#include <vector>

#include "body/motion.h"
#include "io/imu_recording.h"
#include "io/npz.h"
#include "pipeline/tracker.h"

namespace psp::pipeline {

struct TrackResult {
  body::Motion motion;                         // on the tracker's body, 60 Hz
  std::vector<std::array<double, 2>> contact;  // per frame: left / right foot contact probability
  std::vector<std::array<Vec3, 2>> grf_w;  // per frame: ground reaction force per foot, N (physics)
  double median_us = 0, p99_us = 0;        // per frame, this thread
  long nonfinite = 0, physics_fallbacks = 0;
};

/// Runs from the ground truth's first frame when the recording has one and from_gt (digest 4.1),
/// else from the T-pose at the origin.
TrackResult track_recording(const TrackerModel& model, const io::ImuRecording& rec,
                            bool progress = true, bool from_gt = true);

/// The result's per-frame extras for io::write_smpl_npz: contact (N x 2), grf (N x 2 x 3).
std::vector<io::NpyArray> result_extras(const TrackResult& r);

}  // namespace psp::pipeline
