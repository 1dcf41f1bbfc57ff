// Acclaim ASF (skeleton) / AMC (motion) files, as used by CMU and HDM05.
//
// Conventions of the format (CMU "ASF/AMC" notes; AMC parsers agree):
// - lengths in the file's unit, metres = value * 0.0254 / (:units length), e.g. 0.45 -> 0.05644;
// - each bone has `axis ax ay az ORDER`: C = extrinsic Euler (first axis applied first);
// - a bone's motion M is the extrinsic composition of its dof angles, in the listed dof order;
// - the bone's world rotation is R_parent * C M C^-1, and its end is its start plus
//   length * R * direction. PSP turns each bone into a joint at the bone's start, so the rest
//   pose has every joint frame aligned with the world, as in BVH.
// Files may be Latin-1 with CRLF line ends.
#pragma once

#include <string>

#include "core/text_reader.h"
#include "io/source_skeleton.h"

namespace psp::io {

/// A parsed ASF skeleton, ready to read AMC motions onto.
struct AsfSkeleton {
  std::string file;
  SourceSkeleton skeleton;  // joint 0 is "root"; joint i > 0 is bone i at its start
  std::vector<Mat3> C;      // axis rotation per joint (n_joints)
  std::vector<std::vector<std::string>> dofs;  // per joint: "rx", "ry", "rz", "tx", ..., "l"
  std::vector<std::string> root_order;  // AMC value order of the root, e.g. TX TY TZ RX RY RZ
  std::string root_axis = "XYZ";        // rotation order of the root
  Vec3 root_position = Vec3::Zero();    // metres
  double metres_per_unit = 0.0254;
  double radians_per_angle_unit = M_PI / 180.0;
};

AsfSkeleton read_asf(const TextFile& file);
AsfSkeleton read_asf(const std::string& path);

struct AmcReadParams {
  double fps = 120.0;  // AMC files carry no rate: CMU and HDM05 capture at 120 Hz
  long max_frames = 10'000'000;
};

/// Reads an AMC motion onto an ASF skeleton; throws psp::ParseError on bad input.
SourceMotion read_amc(const TextFile& file, const AsfSkeleton& asf,
                      const AmcReadParams& params = {});
SourceMotion read_amc(const std::string& path, const AsfSkeleton& asf,
                      const AmcReadParams& params = {});

/// Finds the ASF for an AMC path: in its folder or a sibling `asf/` folder, the .asf whose name is
/// the longest prefix of the AMC's name (HDM_bd_squat_001_120.amc -> HDM_bd.asf, 05_01.amc ->
/// 05.asf). Returns "" if none.
std::string find_asf_for(const std::string& amc_path);

}  // namespace psp::io
