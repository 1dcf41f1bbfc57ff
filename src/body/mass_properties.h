// Mass, centre of mass and inertia of a body and of its 24 segments, from its rest mesh:
// voxelise the closed surface, give each voxel the skin weights of its nearest vertices, and
// split its mass across joints by weight (digest 5.4, articulate's physical_properties).
#pragma once

#include <array>

#include "body/body_model.h"

namespace psp::body {

struct MassParams {
  double voxel_m = 0.01;  // grid spacing
  double density =
      985.0;           // kg/m^3, whole-body average (issue 3; Drillis segment densities ~1.0-1.1)
  int neighbours = 4;  // vertices whose weights are averaged per voxel
  bool validate(std::string* error) const;
};

/// Inertial properties of one segment (the body part that joint j moves).
struct SegmentInertia {
  double mass = 0;  // kg
  Vec3 com_j =
      Vec3::Zero();  // centre of mass relative to the joint, joint (= world at rest) frame, m
  Mat3 inertia = Mat3::Zero();  // about the centre of mass, joint frame, kg m^2
};

struct MassProperties {
  double volume_m3 = 0;
  double mass = 0;            // kg
  Vec3 com_w = Vec3::Zero();  // whole-body centre of mass in the rest pose, world
  std::array<SegmentInertia, kNumJoints> segments{};
  long n_voxels = 0;
  long odd_columns = 0;  // voxel columns whose surface crossings did not pair up (holes)
};

/// Computes the properties of a body in its rest pose. Allocates; not for the per-frame path.
MassProperties mass_properties(const BodyMesh& mesh, const BodyShape& shape,
                               const MassParams& params = {});

/// Segment groups of the body-segment-parameter tables, and their mass fractions in percent of
/// the whole body (per single limb segment).
enum class SegmentGroup { kHeadNeck, kTrunk, kUpperArm, kForearm, kHand, kThigh, kShank, kFoot };
constexpr int kNumGroups = 8;
const char* segment_group_name(SegmentGroup g);  // "headneck", "trunk", "arm", ... (table names)
SegmentGroup segment_group_of_joint(int j);
/// Percent of body mass in each group (limbs: one side, the mean of left and right).
std::array<double, kNumGroups> group_mass_percent(const MassProperties& m);

}  // namespace psp::body
