// Wavefront OBJ export of a mesh (vertices in metres, quads or triangles).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/rotation.h"

namespace psp::io {

/// Writes v/f records (1-based; a quad whose last two indices agree is written as a triangle).
/// The file is replaced only when complete.
void write_obj(const std::string& path, const std::vector<Vec3>& vertices,
               const std::vector<std::array<int, 4>>& faces, const std::string& comment = "");

}  // namespace psp::io
