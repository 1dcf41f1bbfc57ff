// Retargeting a source-skeleton motion onto the 24-joint PSP skeleton of a given body, through
// world-space bone directions (source rest poses are generally not T-poses).
//
// Method (docs/retargeting.md has the derivation):
// 1. Every mapped PSP joint j aims at its first mapped descendant a; the PSP rest direction
//    d_j = P_a - P_j is matched to the source's current direction p_src(a) - p_src(j). The base
//    rotation G_src(j, t) C_j (C_j from the source rest, so twist follows the source joint)
//    is corrected by the smallest swing that makes the directions agree exactly.
// 2. The branching joints (Pelvis, Spine3) take the weighted Kabsch rotation of their frame
//    vectors (hips + spine; neck + shoulders): no single bone fixes them.
// 3. Twist about each bone is fixed by anatomy, not by the source rig's local axes: thigh,
//    shank and ankle twists put the knee/ankle hinge on the PSP x axis, upper arm and forearm
//    twists put the elbow hinge on the y axis, the spine, neck, collar and wrist joints get a
//    zero mean twist relative to their parent. Each is one constant per clip.
// 4. Leaves (head, hands, feet without a mapped child) keep their source rotation relative to
//    their nearest mapped ancestor; unmapped joints get the identity.
// 5. The root translation is scaled by the leg-length ratio (thigh + shank) of target and
//    source about the hip midpoint; the floor y = 0 is put at the lowest height that the
//    lowest heel/toe point holds for floor_hold_s (so a one-frame glitch does not lift the
//    clip, while a stance does define the floor).
#pragma once

#include <string>
#include <vector>

#include "body/motion.h"
#include "io/source_skeleton.h"
#include "retarget/name_maps.h"

namespace psp::retarget {

struct RetargetParams {
  int rest_frame = -1;         // >= 0: use this frame as the source rest (e.g. a T-pose frame 0)
  bool fit_floor = true;       // put the lowest foot points on y = 0
  double floor_hold_s = 0.02;  // the floor is the lowest height a foot point holds this long
  bool fix_twist = true;       // anatomical twist rules (step 3)
  bool upright_pelvis = true;  // standing frames come out with an upright pelvis (step 2b)
  bool validate(std::string* error) const;
};

/// Fidelity of one retargeted clip: angles between source and retargeted bone directions.
struct RetargetReport {
  std::string family;  // the joint-map family used
  int n_frames = 0;
  double source_fps = 0;
  double scale = 1;                // translation scale (target / source leg length)
  double floor_offset = 0;         // metres added to y to put the floor at 0
  double pelvis_turn_deg = 0;      // constant pitch that makes standing frames upright (step 2b)
  double mean_bone_error_deg = 0;  // over bones and frames
  double max_bone_error_deg = 0;
  std::array<double, body::kNumJoints> bone_mean_deg{};  // per bone (parent -> j), -1 if unmeasured
  std::array<double, body::kNumJoints> bone_max_deg{};
  std::array<double, body::kNumJoints> twist_fix_deg{};  // constant twist correction per joint
  double raw_mean_bone_error_deg = 0;  // the same against the PSP bone itself: includes rest-shape
  double raw_max_bone_error_deg = 0;   // differences (e.g. where the hips sit on the pelvis)
  double lowest_foot_m = 0;     // lowest heel/toe point over the clip (y), after the floor fit
  int lowest_foot_frame = 0;    // source frame where it happens
  double frames_below_1cm = 0;  // fraction of frames with a foot point below -1 cm
};

/// Retargets src onto body `target` with joint map `map`. Frame rate is kept (resample after).
body::Motion retarget_motion(const io::SourceMotion& src, const JointMap& map,
                             const body::BodyShape& target, const RetargetParams& params = {},
                             RetargetReport* report = nullptr);

}  // namespace psp::retarget
