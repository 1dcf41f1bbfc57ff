// Scoring the retargeters (R_a, R_v) against feeding their inputs unchanged (issue 5 acceptance:
// R_a must cut the error of the accelerations fed to the estimator by half on child bodies).
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "nn/fast_net.h"
#include "nn/pose_features.h"
#include "synth/synth_clip.h"

namespace psp::eval {

/// RMSE of the network and of the unchanged input against the target, overall and (R_a) per IMU,
/// in m/s^2 (R_a) or m/s (R_v), over the clips' whole lengths, streamed as at run time.
nlohmann::json retarget_score(const nn::FastNet& net, nn::SubNet which,
                              const std::vector<synth::SynthClip>& clips);

}  // namespace psp::eval
