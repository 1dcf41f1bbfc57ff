// The pose estimators, streamed one frame at a time without LibTorch (digest 1.4, 1.5):
//   PIP-style: leaf joints (RNN with init) -> all joints -> 15 reduced rotations, velocities,
//   contacts; PNP-style: fictitious-acceleration MLP -> leaf IMU sites (RNN with init,
//   auto-regressive through
//     the MLP) -> joints -> rotations; FK of the pose -> velocities, contacts.
// EstimatorModel is constant (weights + the template body); EstimatorState is one stream. Both
// predict for the template body: PSP feeds them R_a's accelerations (paper Fig. 1).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "body/skeleton.h"
#include "nn/fast_net.h"
#include "nn/pose_features.h"

namespace psp::nn {

enum class EstimatorKind { pip, pnp };

struct EstimatorModel {
  EstimatorKind kind = EstimatorKind::pnp;
  std::vector<FastNet> nets;  // subnets_of(kind) order
  body::BodyShape body;       // the template the networks learned
  std::array<Vec3, kImus>
      imu_offsets_j{};  // template IMU sites, joint frames (PNP's initial state)
};

/// Reads DIR/<subnet>.npz for every sub-network of `kind` ("pip" or "pnp").
/// With `partial`, stops at the first missing network after the rotation net (velocity and contact
/// nets then output zeros / 0.5: for validation while training).
EstimatorModel load_estimator(const std::string& dir, EstimatorKind kind, bool partial = false);
EstimatorKind estimator_kind(const std::string& name);  // "pip" | "pnp", else psp::Error

struct EstimatorOutput {
  std::array<Mat3, body::kNumJoints>
      R_local;  // assembled pose (local[0] = measured root orientation)
  std::array<Vec3, body::kNumJoints>
      joints_r;  // network joint positions, root frame, root-relative (m)
  std::array<Vec3, body::kNumJoints> vel_w;  // joint velocities, world, m/s
  std::array<double, 2> contact{};           // left / right foot contact probability
};

/// The joint positions (joints 1..23, root frame, root-relative, flat) of the template in the pose
/// R_local (24 local rotations; the root's cancels): what PNP's velocity and contact networks read
/// (digest 1.5), at run time of the estimated pose, in training (psp train --upstream) likewise.
void pose_joints69(const EstimatorModel& m, const Mat3* R_local, float* x69);

/// A lost input sample is held this long (0.5 s at 60 Hz); then the sensor rides with the pelvis.
constexpr int kHoldFrames = 30;

struct EstimatorState {
  std::vector<FastState> nets;
  std::vector<float> x, y;                    // scratch (max sizes)
  std::array<float, 15> p_rb{}, p_rb_prev{};  // PNP: leaf sites, root frame (now, previous)
  Vec3 w_rr_prev = Vec3::Zero();
  long frames = 0;
  long nonfinite = 0;    // frames with a non-finite input sample (per sensor: held, or riding
                         // with the pelvis once missing for longer than kHoldFrames)
                         // or output (the last good output, networks restarted from it)
  EstimatorOutput last;  // the last finite output
  ImuFrame last_input;   // the input the networks saw last (every sensor finite)
  std::array<int, kImus> missing{};  // frames each sensor has been non-finite in a row
};

EstimatorState make_state(const EstimatorModel& m);
/// Starts a stream from a known pose (local rotations; the root's is ignored), by default the
/// T-pose.
void estimator_reset(const EstimatorModel& m, EstimatorState& s, const Mat3* R_local24 = nullptr);
/// One calibrated frame -> pose, velocities, contacts. Allocates nothing.
void estimator_step(const EstimatorModel& m, EstimatorState& s, const ImuFrame& f,
                    EstimatorOutput& out);
/// Two streams of one estimator in one step (the tracker's mirrored pass): estimator_step on each,
/// every weight read once for both (fast_step_pair). Allocates nothing.
void estimator_step_pair(const EstimatorModel& m, EstimatorState& s1, EstimatorState& s2,
                         const ImuFrame& f1, const ImuFrame& f2, EstimatorOutput& out1,
                         EstimatorOutput& out2);

}  // namespace psp::nn
