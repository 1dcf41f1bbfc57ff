// glTF 2.0 binary (.glb) export of an animated, skinned body (docs/interchange.md): the 24 joints
// as a node hierarchy (rest offsets as translations; glTF's frame is ours: +Y up, +Z forward,
// +X the body's left, metres), a skinned mesh (the MPFB2 body at the user's size, or boxes along
// the bones when no mesh is available), one animation (per-joint rotations, the root's
// translation, linear, at the motion's rate). read_glb is the structural check the tests use.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "body/motion.h"

namespace psp::io {

/// A triangle mesh skinned to the 24 joints, in the rest T-pose of the motion's body.
struct SkinnedMesh {
  std::vector<Vec3> rest;
  std::vector<std::array<int, 3>> triangles;
  body::SkinWeights skin;
};
/// From a body model's quads (a repeated third index is a triangle).
SkinnedMesh skinned_mesh(const body::BodyMesh& mesh);
/// Boxes along the bones of a shape, each rigid to its parent joint (the skeleton as a body).
SkinnedMesh bone_boxes(const body::BodyShape& shape);

struct GltfParams {
  std::array<float, 4> color{0.85f, 0.62f, 0.45f, 1.0f};  // base colour, RGBA
  std::string name = "psp";
};

/// The .glb bytes; throws psp::Error for an empty motion.
std::string glb_bytes(const body::Motion& m, const SkinnedMesh& mesh, const GltfParams& p = {});
/// Writes OUT.glb (replaced only when complete).
void write_glb(const std::string& path, const body::Motion& m, const SkinnedMesh& mesh,
               const GltfParams& p = {});

/// What a glb holds, read back and checked (header, chunks, every accessor inside its buffer
/// view, counts and types as PSP writes them); throws psp::Error naming what is wrong.
struct GlbContents {
  int nodes = 0, joints = 0, vertices = 0, triangles = 0, frames = 0;
  std::vector<int> parent;                                   // per joint node (-1: root)
  std::vector<Vec3> rest_translation;                        // per joint node
  std::vector<float> times;                                  // animation input
  std::vector<std::array<Quat, body::kNumJoints>> rotation;  // [frame][joint]
  std::vector<Vec3> root_translation;                        // [frame]
  std::vector<Vec3> positions;                               // mesh rest positions
  std::vector<std::array<int, 4>> skin_joints;               // JOINTS_0
  std::vector<std::array<float, 4>> skin_weights;            // WEIGHTS_0
  std::vector<Eigen::Matrix4d> inverse_bind;                 // per joint
};
GlbContents read_glb(const std::string& path);

}  // namespace psp::io
