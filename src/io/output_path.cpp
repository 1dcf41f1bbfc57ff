#include "io/output_path.h"

#include <filesystem>

#include "core/error.h"
#include "core/text_reader.h"

namespace psp::io {

namespace fs = std::filesystem;

void check_output(const std::string& out, const std::vector<std::string>& inputs,
                  const char* option, const std::vector<std::string>& extensions) {
  if (!extensions.empty()) {
    const std::string ext = to_lower(fs::path(out).extension().string());
    std::string list;
    bool ok = false;
    for (const auto& e : extensions) ok |= e == ext, list += (list.empty() ? "" : " or ") + e;
    if (!ok) throw Error(std::string(option) + " " + out + ": " + list + " expected");
  }
  std::error_code ec;
  const fs::path o = fs::weakly_canonical(out, ec);
  for (const auto& in : inputs) {
    if (in.empty()) continue;
    std::error_code e1, e2;
    const bool same = fs::exists(out, e1) && fs::exists(in, e2) ? fs::equivalent(out, in, e1)
                                                                : o == fs::weakly_canonical(in, e2);
    if (same)
      throw Error(std::string(option) + " " + out + ": is the input file " + in +
                  "; refusing to overwrite it");
  }
}

}  // namespace psp::io
