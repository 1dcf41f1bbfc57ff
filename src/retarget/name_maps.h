// Which source joint drives each of the 24 PSP joints: built-in maps for the common skeleton
// families and user maps from JSON.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "body/skeleton.h"
#include "io/source_skeleton.h"

namespace psp::retarget {

/// For each PSP joint, the index of the source joint that drives it, or -1 (unmapped).
struct JointMap {
  std::string family;  // e.g. "bandai", "cmu-asf", "user"
  std::array<int, body::kNumJoints> source{};
};

/// Names of the built-in families, in the order they are tried.
std::vector<std::string> builtin_families();

/// Picks the built-in family that resolves the largest share of its names on this skeleton
/// (names compared case-insensitively after dropping a "namespace:" prefix). Throws psp::Error
/// listing the unmapped PSP joints if no family maps every required joint.
JointMap detect_joint_map(const io::SourceSkeleton& skel, const std::string& file = "");

/// A built-in family by name (throws if unknown or if required joints are missing).
JointMap builtin_joint_map(const io::SourceSkeleton& skel, const std::string& family,
                           const std::string& file = "");

/// A user map from a JSON file: {"Pelvis": "hip", "L_Hip": "thigh.L", ...} (PSP joint name ->
/// source joint name; "" or absent = unmapped). Throws naming the file and key on bad entries
/// and listing the required joints left unmapped.
JointMap read_joint_map(const std::string& json_path, const io::SourceSkeleton& skel);

/// A built-in family's first source name per PSP joint ("" where the family has no such joint),
/// e.g. for building a rig of that family in tests. Throws psp::Error for an unknown family.
std::array<std::string, body::kNumJoints> family_joint_names(const std::string& family);

/// PSP joints a map must drive: pelvis, legs to the ankles, Spine3, neck, head, arms to wrists.
bool joint_required(int j);

}  // namespace psp::retarget
