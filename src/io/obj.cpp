#include "io/obj.h"

#include <fmt/format.h>

#include <cstdio>
#include <fstream>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::io {

void write_obj(const std::string& path, const std::vector<Vec3>& v,
               const std::vector<std::array<int, 4>>& faces, const std::string& comment) {
  std::string out;
  if (!comment.empty()) out += "# " + comment + "\n";
  out += "# PSP frame: x = left, y = up, z = forward, metres\n";
  for (const Vec3& p : v) out += fmt::format("v {:.6f} {:.6f} {:.6f}\n", p.x(), p.y(), p.z());
  for (const auto& f : faces) {
    if (f[3] == f[2])
      out += fmt::format("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    else
      out += fmt::format("f {} {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1, f[3] + 1);
  }
  write_text_file(path, out);
}

}  // namespace psp::io
