// One entry point for motion files: BVH or ASF/AMC in, a 60 Hz motion on a PSP body out.
#pragma once

#include <algorithm>
#include <string>

#include "body/motion.h"
#include "io/bvh.h"
#include "retarget/retarget.h"

namespace psp::retarget {

struct MotionLoadParams {
  io::LengthUnit unit = io::LengthUnit::kAuto;  // BVH length unit
  double source_fps = 0.0;                      // > 0 overrides the file's rate (AMC: default 120)
  std::string asf;                              // AMC: skeleton file ("" = look next to it)
  std::string joint_map;                  // JSON joint map ("" = a map.json beside the file, else
                                          // detect the family)
  double fps = 60.0;                      // output rate
  int skip_frames = 0;                    // dropped from the start before resampling (T-pose frame)
  const body::BodyShape* body = nullptr;  // target body (nullptr = the template)
  bool keep_psp_skeleton = true;  // a file already on the PSP skeleton keeps its own bone offsets
  RetargetParams retarget;
};

/// Frame 0 of the file is a T-pose (CMU iClone conversions): use it as the source rest pose and
/// drop it from the motion.
inline void use_tpose_first_frame(MotionLoadParams& p) {
  p.retarget.rest_frame = 0;
  p.skip_frames = std::max(p.skip_frames, 1);
}

/// The joint map that goes with a motion file when none is given: `map.json` in its folder (the
/// converted shared sets ship one), or "" when there is none.
std::string sibling_joint_map(const std::string& motion_path);

/// Reads the source motion of a .bvh or .amc file (no retargeting).
io::SourceMotion read_source_motion(const std::string& path, const MotionLoadParams& params = {});

/// Reads, retargets onto the body and resamples. `report` (optional) gets the fidelity numbers.
body::Motion load_motion(const std::string& path, const MotionLoadParams& params = {},
                         RetargetReport* report = nullptr);

/// True if the source skeleton is the PSP 24-joint skeleton (as the BVH writer writes it).
bool is_psp_skeleton(const io::SourceSkeleton& s);

}  // namespace psp::retarget
