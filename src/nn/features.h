// Network inputs and targets assembled from synthesized sequences (docs/synth.md keys), without
// LibTorch. Accelerations are divided by kAccScale (TransPose's acc_scale, digest 1.2) so that they
// share the range of the other inputs.
#pragma once

#include <string>
#include <vector>

#include "nn/rnn.h"

namespace psp::nn {

constexpr float kAccScale = 30.0f;  // m/s^2 (digest 1.2: TransPose acc_scale)

/// R_a (paper Eq. 1 context): input [target IMU free accelerations (18) / 30, bone lengths b (23)],
/// target: the template body's IMU free accelerations (18) / 30.
Sequence ra_sequence_from_npz(const std::string& npz_path);
/// The same sequence's "no retargeting" baseline: the target accelerations as the prediction.
std::vector<float> ra_identity_prediction(const Sequence& s);

/// Root-mean-square error between a prediction and a sequence's targets, per IMU (6), in m/s^2.
std::vector<double> ra_rmse_per_imu(const Sequence& s, const std::vector<float>& prediction);

/// All npz files of a folder (sorted).
std::vector<std::string> npz_files(const std::string& dir);

}  // namespace psp::nn
