// Running an estimator over synthesized sequences as the papers test it (digest 4.1: initialised
// from the first ground-truth frame) and scoring it.
#pragma once

#include <vector>

#include "eval/pose_metrics.h"
#include "nn/estimator.h"
#include "synth/synth_clip.h"

namespace psp::eval {

struct EstimatorScore {
  PoseErrors pose;              // digest 4.1 metrics on the template body
  double contact_accuracy = 0;  // thresholded at 0.5, both feet
  double velocity_rmse = 0;     // joint velocities, m/s (template body, world frame norm per joint)
  long nonfinite = 0;
  double us_per_frame = 0;
};

/// Scores `model` on the clips (their target-body signals; the template's pose as ground truth).
/// max_frames > 0 cuts each clip (for quick per-epoch validation).
EstimatorScore score_estimator(const nn::EstimatorModel& model,
                               const std::vector<synth::SynthClip>& clips, int max_frames = 0);

}  // namespace psp::eval
