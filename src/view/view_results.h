// What `psp view` shows: every input (PSP's SMPL npz results, AMASS npz, BVH, ASF/AMC, glb) made
// into an animated glb of the skinned body at its wearer's size (the MPFB2 mesh when the data
// folder is there, else boxes along the bones) plus per-frame extras for the page: foot contacts,
// ground reaction forces and, against a ground truth, the joint position error.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "body/mpfb2.h"
#include "io/gltf.h"
#include "pipeline/tracker.h"

namespace psp::view {

struct ViewOptions {
  double height_m =
      0;  // for files that do not name their wearer (0: the file's, else the template)
  double age = -1;
  char sex = 'm';
  std::string gt;        // a result to score the others against (joint error per frame)
  std::string data_dir;  // MPFB2 meshes from here ("" = the default data folder, if present)
  bool mesh = true;      // false: always the bone boxes
};

struct ViewResult {
  std::string name, glb;  // glb bytes
  nlohmann::json meta;    // {name, frames, fps, height, mesh, contact, grf, error_cm, is_gt}
};

/// MPFB2's assets from the data folder ("" = the default), or null when there is none.
std::shared_ptr<const body::Mpfb2Assets> optional_mpfb2(const std::string& data_dir);

/// The body a motion is shown on: its skeleton and skinned mesh — the MPFB2 body of the spec when
/// assets are given, else the tracker's body with boxes along its bones.
struct ShownBody {
  body::BodyShape shape;
  io::SkinnedMesh mesh;
  bool mpfb2 = false;
  std::string describe;
};
ShownBody shown_body(const body::BodySpec& spec, const body::Mpfb2Assets* assets);

/// Throws psp::Error naming the file that cannot be read.
std::vector<ViewResult> prepare_view(const std::vector<std::string>& files, const ViewOptions& o);

}  // namespace psp::view
