// What `psp view` shows: every input (PSP's SMPL npz results, AMASS npz, BVH, ASF/AMC, glb) made
// into an animated glb of the skinned body at its wearer's size (the MPFB2 mesh when the data
// folder is there, else boxes along the bones) plus per-frame extras for the page: foot contacts,
// ground reaction forces and, against a ground truth, the joint position error.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace psp::view {

struct ViewOptions {
  double height_m = 0;        // for files that do not name their wearer (0: the file's, else the template)
  double age = -1;
  char sex = 'm';
  std::string gt;             // a result to score the others against (joint error per frame)
  std::string data_dir;       // MPFB2 meshes from here ("" = the default data folder, if present)
  bool mesh = true;           // false: always the bone boxes
};

struct ViewResult {
  std::string name, glb;      // glb bytes
  nlohmann::json meta;        // {name, frames, fps, height, mesh, contact, grf, error_cm, is_gt}
};

/// Throws psp::Error naming the file that cannot be read.
std::vector<ViewResult> prepare_view(const std::vector<std::string>& files, const ViewOptions& o);

}  // namespace psp::view
