// Linear blend skinning on the 24-joint skeleton.
#pragma once

#include <vector>

#include "body/body_model.h"
#include "body/kinematics.h"

namespace psp::body {

/// v' = sum_j w_j (R_wj (v - J_j) + J'_j), with J the rest joint positions of the mesh, and R_wj,
/// J' = posed.R_wj, posed.p_wj the posed global rotations and joint positions (out is resized
/// once; no allocation when it already has the right size).
void skin_vertices(const std::vector<Vec3>& rest, const SkinWeights& skin,
                   const std::array<Vec3, kNumJoints>& J_rest, const FkFrame& posed,
                   std::vector<Vec3>& out);

/// The mesh posed by one motion frame (local rotations + root) of a body model.
void pose_mesh(const BodyModel& body, const Mat3* R_local, const Vec3& root_w,
               std::vector<Vec3>& out);

}  // namespace psp::body
