// A motion on any source skeleton (as read from BVH or ASF/AMC), before retargeting.
#pragma once

#include <string>
#include <vector>

#include "core/rotation.h"

namespace psp::io {

/// Topology and rest offsets of a source skeleton. In its rest pose (all local rotations
/// identity) every joint frame is aligned with the source world frame.
/// The most joints a source skeleton may have (the iClone rigs have 99, with fingers and twist
/// bones).
constexpr int kMaxSourceJoints = 1000;
/// The largest joint translation accepted, metres (BVH offsets of 1e300, ASF lengths of 3.4e38
/// passed into the outputs before).
constexpr double kMaxSourceMetres = 1e4;

struct SourceSkeleton {
  std::vector<std::string> names;
  std::vector<int> parents;     // -1 for the root; parents precede children
  std::vector<Vec3> offsets;    // rest offset from the parent, parent frame, metres
  std::vector<Vec3> end_sites;  // End Site offset per joint in its own frame, metres (0 if none)

  int size() const { return int(names.size()); }
  /// Index of a joint by exact name, or -1.
  int find(const std::string& name) const;
};

/// Per-frame local transforms of a source skeleton.
struct SourceMotion {
  std::string file;    // where it came from (for messages)
  std::string format;  // "bvh" or "asf/amc"
  SourceSkeleton skeleton;
  double fps = 0.0;
  int n_frames = 0;
  std::vector<Mat3> R_local;  // (n_frames * n_joints) R_parent,joint
  std::vector<Vec3> t_local;  // (n_frames * n_joints) joint origin in the parent frame, metres;
                              // for the root: its world position. Equals the rest offset for
                              // joints without position channels.
  const Mat3* rotations(int f) const { return R_local.data() + size_t(f) * skeleton.size(); }
  const Vec3* translations(int f) const { return t_local.data() + size_t(f) * skeleton.size(); }
};

/// World rotations and positions of every joint at one frame (output vectors are resized).
void source_fk(const SourceMotion& m, int frame, std::vector<Mat3>& R_w, std::vector<Vec3>& p_w);
/// The same for the rest pose (identity rotations, rest offsets, root at the origin).
void source_rest_fk(const SourceSkeleton& s, std::vector<Vec3>& p_w);

}  // namespace psp::io
