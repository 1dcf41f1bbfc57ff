// What the networks see and predict, assembled without LibTorch from calibrated IMU frames
// (inference) and, through train/sequences.h, from `psp synth` sequences (training, validation).
// One place for every layout and scaling of digest sections 0, 1.2, 1.4 and 1.5, so training and
// inference cannot drift apart.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "body/imu_sites.h"
#include "body/skeleton.h"
#include "core/imu_frame.h"
#include "core/rotation.h"
#include "nn/rnn.h"

namespace psp::nn {

// joint sets (digest 0)
constexpr std::array<int, 5> kLeafJoints{7, 8, 12, 20, 21};
constexpr std::array<int, 15> kReducedJoints{1, 2, 3, 4, 5, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19};
constexpr std::array<int, 9> kIgnoredJoints{0, 7, 8, 10, 11, 20, 21, 22, 23};

// scalings
constexpr float kPipVelScale = 3;        // PIP rnn4 output x 3 = m/s (digest 1.4)
constexpr float kPnpAccScale = 20;       // PNP: accelerations / 20 (digest 1.5)
constexpr float kPnpGyroScale = 4;       // angular velocity / 4
constexpr float kPnpGyroDotScale = 400;  // angular acceleration / 400
constexpr float kPnpVelScale = 2;        // velocities / 2, joint-velocity output x 2
constexpr float kPnpFictScale = 5;       // fictitious-acceleration output x 5
constexpr float kRaAccScale =
    30;  // R_a: accelerations / 30 in and out (TransPose acc_scale, digest 1.2)
constexpr float kRvVelScale = 2;  // R_v: joint velocities / 2 in and out (as PNP's)

// the decoded `psp synth` sequence (SynthClip): synth/synth_clip.h

// --- per-frame inputs -----------------------------------------------------------------------

/// PIP / TransPose root-relative input (digest 1.2), 72 floats, no scaling (PIP).
void pip_imu_input(const ImuFrame& f, float* x72);

/// PNP's root-frame "static" quantities (digest 1.5): a_sta = R_root^T a_i / 20 (18),
/// R_sta = R_root^T R_i (54, row-major), w_rr = root angular velocity in the root frame, rad/s.
struct PnpStatic {
  std::array<float, 18> a_sta;
  std::array<float, 54> R_sta;
  Vec3 w_rr = Vec3::Zero();
};
void pnp_static(const ImuFrame& f, PnpStatic& out);
/// The kinematic network's input (90, issue 18): only what does not scale with the body at equal
/// timing: R_sta (54), every sensor's angular velocity in the root frame / 4 (18), and the
/// accelerations' shapes without their sizes: the five leaf-minus-root ones and the root's, in
/// the root frame, each divided by its own running RMS (18). The running mean squares are the
/// stream's state (time constant kKinRmsSeconds), the same in training and at run time.
/// With kKinInputsRatios (96, `psp train --kin-ratios`) six more: every one of those six running
/// RMS against their mean, 0.5 ln(ms_i / mean ms): the sensors' relative sizes, which the shapes
/// drop and a body k times the size also leaves unchanged (all six scale by k).
inline constexpr double kKinRmsSeconds = 2.0;
inline constexpr int kKinInputs = 90, kKinInputsRatios = 96;
struct KinInputState {
  std::array<double, kImus> mean_sq{};
  bool started = false;
};
/// x: kKinInputs floats, or kKinInputsRatios with `relative_sizes` (the first 90 the same).
void kin_input(const ImuFrame& f, double fps, KinInputState& state, float* x,
               bool relative_sizes = false);
/// Leaf-minus-root accelerations in the root frame / 20 (15): the kinematic network's target on
/// the template, and what the wearer's sensors measure of the same quantity.
void relative_acc(const ImuFrame& f, float* a15);
/// PL-A input (108): [a_sta/20, R_sta, w_rr/4, w_dot/400, v_rb/2 (15), p_rb (15)].
void pnp_fict_input(const PnpStatic& s, const Vec3& w_dot, const float* v_rb15, const float* p_rb15,
                    float* x108);
/// Compensated leaf accelerations / 20 (15): (a_leaf - a_root)/20 - fict_scaled * 5 / 20.
void pnp_dyn_acc(const PnpStatic& s, const float* fict15_scaled, float* a15);

// --- targets ---------------------------------------------------------------------------------

/// Leaf-IMU site positions relative to the pelvis site, in the root frame (PNP p_RB), 15.
void leaf_imu_positions(const std::array<Vec3, kImus>& pos_w, const Mat3& R_root, float* p15);
/// 15 reduced joints, root-frame global rotations R_root^T R_j, 6D (90), from local rotations.
void reduced_r6d(const std::array<Mat3, body::kNumJoints>& R_local, float* r90);
/// Pose assembly (digest 1.4): 6D root-frame globals of the reduced joints + measured root
/// orientation -> 24 local rotations (ignored joints identity, local[0] = R_root).
void assemble_pose(const float* r90, const Mat3& R_root, Mat3* R_local24);

// --- training sequences ----------------------------------------------------------------------

enum class SubNet {
  ra,
  rv,
  pip_leaf,
  pip_joint,
  pip_rot,
  pip_vel,
  pip_contact,
  pnp_fict,
  pnp_leaf,
  pnp_joint,
  pnp_rot,
  pnp_vel,
  pnp_contact,
  kin  // the template's relative accelerations from size-free signals (issue 18, docs/shape.md)
};

/// Sizes, kind, loss and the augmentation noise (per input, scaled units) of one network.
struct SubNetSpec {
  SubNet net;
  const char* name;
  RnnConfig config;  // in, out, kind, init, input_linear; hidden / layers are defaults
  Loss loss = Loss::mse;
  std::vector<float> noise;  // per input
};
SubNetSpec subnet_spec(SubNet net);
/// The sub-networks of an estimator, in training order ("pip", "pnp", "ra", "rv", "kin").
std::vector<SubNet> subnets_of(const std::string& estimator);

// training sequences from synthesized clips: train/sequences.h

}  // namespace psp::nn
