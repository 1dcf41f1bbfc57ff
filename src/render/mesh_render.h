// Flat-shaded pictures of body meshes (cairo PNG): several bodies side by side at true scale,
// front and side views, with a height scale.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/rotation.h"

namespace psp::render {

struct MeshView {
  std::vector<Vec3> vertices;  // metres, PSP frame, floor at y = 0
  const std::vector<std::array<int, 4>>* faces = nullptr;
  std::string label;
};

struct MeshRenderParams {
  int px_per_m = 300;     // true scale for every body
  bool side_view = true;  // a side view next to each front view
};

/// Renders the meshes left to right (front view, then side view) on one floor line.
void render_meshes_png(const std::vector<MeshView>& meshes, const std::string& png_path,
                       const MeshRenderParams& params = {});

}  // namespace psp::render
