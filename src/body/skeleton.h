// The SMPL-topology 24-joint skeleton and a body shape on it.
//
// Frame: x = subject's left, y = up, z = forward, metres (core/rotation.h). In the rest T-pose
// every joint frame is aligned with the world, so local rotations are valid SMPL pose parameters.
// Names and parents: pip_pnp_digest.md section 5.1.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "core/rotation.h"

namespace psp::body {

constexpr int kNumJoints = 24;
constexpr int kNumBones = 23;  // one bone per non-root joint: parent(j) -> j

enum Joint : int {
  kPelvis = 0,
  kLHip,
  kRHip,
  kSpine1,
  kLKnee,
  kRKnee,
  kSpine2,
  kLAnkle,
  kRAnkle,
  kSpine3,
  kLFoot,
  kRFoot,
  kNeck,
  kLCollar,
  kRCollar,
  kHead,
  kLShoulder,
  kRShoulder,
  kLElbow,
  kRElbow,
  kLWrist,
  kRWrist,
  kLHand,
  kRHand
};

/// Parent of each joint; -1 for the root (digest 5.1).
extern const std::array<int, kNumJoints> kParents;
/// Joint names in SMPL spelling ("Pelvis", "L_Hip", ...).
extern const std::array<const char*, kNumJoints> kJointNames;
/// Index of a joint name (exact SMPL spelling), or -1.
int joint_index(std::string_view name);
/// The left/right counterpart of a joint (itself for the spine).
int mirror_joint(int j);

/// Points of one foot used for contact and the floor: heel and toe, both on the sole.
struct FootPoints {
  Vec3 heel_j = Vec3::Zero();  // heel point in the ankle joint frame (7 or 8), metres
  Vec3 toe_j = Vec3::Zero();   // toe point in the foot joint frame (10 or 11), metres
};

/// The rest shape of one body on the 24-joint skeleton.
struct BodyShape {
  std::string name = "template";
  /// offsets[0]: rest pelvis position with the soles on the floor y = 0 (x = z = 0);
  /// offsets[j > 0]: joint j relative to its parent, in the parent (= world, at rest) frame.
  std::array<Vec3, kNumJoints> offsets{};  // (24 x 3) metres
  std::array<FootPoints, 2> feet{};        // left, right
  double head_top = 0.0;                   // top of the head above the Head joint (y), metres
  double height = 0.0;                     // stature, sole to top of head, metres

  /// Rest (T-pose) joint positions in the world, soles on y = 0.
  std::array<Vec3, kNumJoints> rest_positions() const;
  /// Checks finiteness and sanity (positive height, nonzero limb bones); message on failure.
  bool validate(std::string* error) const;
};

/// The paper's bone-length vector b (23 x 1): |offset_j| for j = 1..23.
using BoneLengths = Eigen::Matrix<double, kNumBones, 1>;
BoneLengths bone_lengths(const BodyShape& shape);

/// The template body (the role SMPL's mean male plays in the paper): the MPFB2 adult of the
/// embedded tables (body_tables.h: male, 30 y, 176.8 cm). Needs no data folder.
const BodyShape& template_body();

/// SMPL male mean-shape offsets (digest 5.2) with a derived sole (pelvis 0.98 m) and head top
/// (0.18 m): the first interim template, kept for reference and comparisons.
const BodyShape& smpl_reference_body();

/// Uniform scaling of a body to a stature in metres (paper Eq. 1: Bone = h / h_s * Bone_s).
BodyShape scale_to_height(const BodyShape& shape, double height_m);

/// Leg length used to scale translations: hip-knee + knee-ankle + ankle height, mean of sides.
double leg_length(const BodyShape& shape);

}  // namespace psp::body
