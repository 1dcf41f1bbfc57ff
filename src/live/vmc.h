// The VMC protocol (field_survey 2.4; OSC over UDP, Performer -> Marionette on 39539): two bundles
// per frame with /VMC/Ext/OK, /VMC/Ext/T, /VMC/Ext/Root/Pos and /VMC/Ext/Bone/Pos for the 22
// Unity HumanBodyBones the 24-joint skeleton has (SMPL's hand ends are not Unity bones). Unity is
// left-handed (x right, y up, z forward); SMPL right-handed with x left, so positions map
// (x, y, z) -> (-x, y, z) and rotations q = (w, x, y, z) -> (w, x, -y, -z) (the mirror S R S,
// S = diag(-1, 1, 1)). Bone rotations are local, identity in the T-pose as in VRM's normalised
// humanoid; Hips carries the world position and orientation, the root stays at the origin.
#pragma once

#include <array>
#include <cstdint>

#include "body/skeleton.h"
#include "live/osc.h"

namespace psp::live {

constexpr int kVmcBones = 22;
/// Unity HumanBodyBones names of SMPL joints 0-21.
extern const std::array<const char*, kVmcBones> kVmcBoneNames;

/// SMPL / PSP model frame -> Unity.
Vec3 unity_from_model(const Vec3& p);
Quat unity_from_model(const Quat& q);

struct VmcFrame {
  double time_s = 0;
  const std::array<Mat3, body::kNumJoints>* R_local = nullptr;  // pose (SMPL local rotations)
  Vec3 root_w = Vec3::Zero();                                   // pelvis, model world frame
  bool tracking = true;                                         // false: a sensor is lost
};

/// A frame is sent as kVmcBundles bundles, each under ~1 KB, as VMC senders do: one 1,844-byte
/// bundle was IP-fragmented on a 1500-byte MTU (Wi-Fi to a phone or a second PC), and a lost
/// fragment loses the whole frame. Part 0: /VMC/Ext/OK, /T, /Root/Pos and the first
/// kVmcBonesInFirst bones; part 1: the other bones.
constexpr int kVmcBundles = 2;
constexpr int kVmcBonesInFirst = 11;
/// Writes one part of the frame, starting the writer's buffer afresh (>= 2 KB never overflows).
void encode_vmc(const body::BodyShape& shape, const VmcFrame& f, int part, OscWriter& w);

}  // namespace psp::live
