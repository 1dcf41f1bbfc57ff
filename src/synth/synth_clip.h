// A `psp synth` sequence as the trainer and the evaluators read it back (docs/synth.md keys), and
// the list of a synthesized folder's sequences.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "body/skeleton.h"
#include "core/imu_frame.h"
#include "io/npz.h"

namespace psp::synth {

/// A `psp synth` sequence, decoded (docs/synth.md keys).
struct SynthClip {
  std::string path;
  int frames = 0;
  double fps = 60;
  std::vector<ImuFrame> tgt_imu, tmpl_imu;            // target body (maybe noisy), template (clean)
  std::vector<std::array<Vec3, kImus>> tmpl_imu_pos;  // template sites, world
  std::vector<std::array<Mat3, body::kNumJoints>> R_local;  // the pose (both bodies)
  std::vector<std::array<Vec3, body::kNumJoints>> tmpl_joints_r,
      tgt_joints_r;  // root frame, root-relative
  std::vector<std::array<Vec3, body::kNumJoints>> tmpl_vel_r, tgt_vel_r;  // root frame, m/s
  std::vector<Vec3> tgt_trans;                     // target body's pelvis, world, m
  std::vector<std::array<float, 2>> foot_contact;  // left, right (heel or toe down)
  std::array<float, body::kNumBones> tgt_b{}, tmpl_b{};
  double tgt_height = 0;
};
/// Reads one sequence; throws psp::Error naming the file and the array.
SynthClip load_synth_clip(const std::string& npz_path);
/// The same from synth::make_sequence's arrays (`where` names them in errors).
SynthClip decode_synth_clip(std::vector<io::NpyArray> arrays, const std::string& where);
/// Reads many on two threads, in order, with a progress bar "load <what>".
std::vector<SynthClip> load_synth_clips(const std::vector<std::string>& npz_paths,
                                        const std::string& what);

/// One sequence of a synthesized folder as its manifest lists it (frames < 0 when the folder has
/// no manifest: hand-made sets).
struct SynthEntry {
  std::string path;
  int frames = -1;
  std::uint64_t seed = 0;
};

/// All npz files of a folder (sorted; none if it does not exist).
std::vector<std::string> npz_files(const std::string& dir);
/// The sequences of a `psp synth` folder's split: as its manifest.json lists them (FOLDER or, for
/// FOLDER = OUT/<split>, its parent), so stray files of another run are never read; throws naming
/// the folder if the manifest says the run did not finish or lists a missing file. Folders without
/// a manifest (shards, hand-made sets): the npz files in FOLDER/<split>, else in FOLDER.
/// The shards of `psp synth --shard i/n` (manifest-i-of-n.json, no manifest.json) are merged; a
/// missing shard i of n is an error naming it.
std::vector<SynthEntry> synth_entries(const std::string& folder, const char* split);
/// synth_entries' paths.
std::vector<std::string> synth_files(const std::string& folder, const char* split);

}  // namespace psp::synth
