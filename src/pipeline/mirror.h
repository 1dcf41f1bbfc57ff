// Left-right mirroring of one stream's inputs and outputs (TrackerParams::mirror_average): the
// reflection S = diag(-1, 1, 1) in the world (x = left), the same one psp synth --mirror applies to
// motion before synthesis (synth/augment.h), so a mirrored stream is one the networks were trained
// on. Under S a rotation R becomes S R S, a position or acceleration S v, and an angular velocity
// (a pseudo-vector) -S w; left and right sensors, joints, bones and feet swap.
#pragma once

#include <array>

#include "body/skeleton.h"
#include "core/imu_frame.h"
#include "nn/estimator.h"

namespace psp::pipeline {

/// The sensor that sensor i becomes (left and right forearms, lower legs swap; head, pelvis stay).
int mirror_imu(int i);
/// The frame the mirror image of the wearer would give. `out` may not alias `in`.
void mirror_frame(const ImuFrame& in, ImuFrame& out);
/// Bone lengths (bone k ends at joint k + 1) of the mirrored body.
std::array<float, body::kNumBones> mirror_bones(const std::array<float, body::kNumBones>& b);
/// 24 local rotations / 24 vectors of the mirrored pose. `out` may not alias `in`.
void mirror_pose(const Mat3* R_local24, Mat3* out24);
void mirror_vectors(const Vec3* v24, Vec3* out24);
/// An estimator output of the mirrored stream, mirrored back (pose, joints, velocities, contacts).
void mirror_output(const nn::EstimatorOutput& in, nn::EstimatorOutput& out);
/// Five leaf-sensor vectors (the forearms, lower legs, head; 5 x 3 floats, e.g. leaf-minus-root
/// accelerations in the root frame, which a reflection maps like world vectors) of the mirrored
/// stream, mirrored back. `out` may not alias `in`.
void mirror_leaf_vectors(const float* in15, float* out15);
/// `a`'s pose becomes the mean of `a`'s and `b`'s: rotations by their normalised quaternion sum
/// (the same hemisphere), joints and contact probabilities arithmetically; velocities stay `a`'s.
void average_pose_into(nn::EstimatorOutput& a, const nn::EstimatorOutput& b);

}  // namespace psp::pipeline
