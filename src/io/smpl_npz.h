// SMPL-family motion in npz files (field_survey 4.1, 4.2; docs/interchange.md):
//   AMASS SMPL+H: poses N x 156 (52 joints x axis-angle: root, 21 body, 30 hand), trans N x 3,
//                 mocap_framerate, betas, gender;
//   AMASS SMPL-X: poses N x 165 (root, 21 body, jaw, 2 eyes, 30 hand), mocap_frame_rate (renamed);
//   SMPL:         poses N x 72 (24 joints), as PSP writes them (psp track / live --record).
// The first 22 joints are SMPL's body joints in SMPL's order and convention (local rotations,
// identity in the rest pose with world-aligned joint frames), PSP's too: they are copied; the
// SMPL hand joints 22 / 23 come from N x 72 files, else identity. AMASS's world is Z-up: root
// orientation and translation are turned into Y-up with C = [[1,0,0],[0,0,1],[0,-1,0]] (the
// convention of TransPose / MobilePoser's preprocessing); files PSP wrote carry up_axis = 'y'
// and are read as they are. `trans` is taken as the pelvis position, and the floor is fitted
// (lowest heel / toe point on y = 0) because SMPL's pelvis rest offset J0(betas) is not known
// without the SMPL model.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "body/motion.h"
#include "body/user_body.h"
#include "io/npz.h"

namespace psp::io {

struct SmplNpzParams {
  const body::BodyShape* body = nullptr;  // the body to put the motion on (nullptr: the template)
  bool fit_floor = true;
};

struct SmplNpzInfo {
  int source_joints = 0;  // 24, 52 or 55
  double source_fps = 0;
  bool z_up = true;
  std::string gender;          // as stored (may be empty)
  std::vector<double> time_s;  // the `time` key of a psp live session (N), else empty
};

/// Reads the motion at its own rate (resample with body::resample); psp::Error naming the file and
/// the key when keys, shapes or dtypes are wrong.
body::Motion read_smpl_npz_motion(const std::string& path, const SmplNpzParams& p = {},
                                  SmplNpzInfo* info = nullptr);

/// True for npz names AMASS uses for motions (*_poses.npz, *_stageii.npz), for folder scans.
bool is_amass_motion_name(const std::string& filename);

/// SMPL-convention npz as PSP writes results (poses N x 72 axis-angle, trans N x 3 = the pelvis
/// position, mocap_framerate, height, bone_lengths, age, gender, up_axis 'y') plus extra arrays.
void write_smpl_npz(const std::string& path, const body::Motion& m, const body::UserBody& b,
                    const body::BodySpec& spec, std::vector<NpyArray> extra = {});
/// The wearer a PSP result npz names (height, age, gender: psp track / live / demo), if any.
std::optional<body::BodySpec> smpl_npz_wearer(const std::string& npz_path);
std::optional<body::BodySpec> smpl_npz_wearer(const std::map<std::string, NpyArray>& arrays,
                                              const std::string& path);

}  // namespace psp::io
