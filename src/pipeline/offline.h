// The tracker over a whole recording (what `psp track` and `psp demo` do), with per-frame latency
// and, when the recording carries ground truth, the digest 4.1 / 4.2 metrics on the wearer's body.
#pragma once

#include <optional>
#include <vector>

#include "body/motion.h"
#include "eval/pose_metrics.h"
#include "eval/translation_metrics.h"
#include "io/imu_recording.h"
#include "io/npz.h"
#include "pipeline/tracker.h"

namespace psp::pipeline {

struct TrackResult {
  body::Motion motion;                      // on the tracker's body, 60 Hz
  std::vector<std::array<double, 2>> contact;  // per frame: left / right foot contact probability
  std::vector<std::array<Vec3, 2>> grf_w;      // per frame: ground reaction force per foot, N (physics)
  double median_us = 0, p99_us = 0;         // per frame, this thread
  long nonfinite = 0, physics_fallbacks = 0;
  std::optional<eval::PoseErrors> pose;     // with ground truth
  std::optional<eval::TranslationErrors> translation;
};

/// Runs from the ground truth's first frame when the recording has one and from_gt (digest 4.1),
/// else from the T-pose at the origin.
TrackResult track_recording(const TrackerModel& model, const io::ImuRecording& rec, bool progress = true, bool from_gt = true);

/// SMPL-convention npz (poses N x 72 axis-angle, trans N x 3 = the pelvis position, mocap_framerate,
/// height, bone_lengths, age, gender, up_axis 'y') plus any extra arrays.
void write_smpl_npz(const std::string& path, const body::Motion& m, const TrackerBody& b, const BodySpec& spec,
                    std::vector<io::NpyArray> extra = {});
/// The result's per-frame extras for write_smpl_npz: contact (N x 2), grf (N x 2 x 3).
std::vector<io::NpyArray> result_extras(const TrackResult& r);

/// The wearer: explicit values win, else the recording's (height_m <= 0 = not given).
BodySpec body_for(const io::ImuRecording& rec, double height_m, double age, char sex);

}  // namespace psp::pipeline
