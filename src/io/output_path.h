// Outputs never replace inputs (issue 16: `track in.npz --out in.npz`, `convert h.bvh h.bvh` and
// `calibrate raw.npz --out raw.npz` overwrote the input without a word).
#pragma once

#include <string>
#include <vector>

namespace psp::io {

/// Throws psp::Error if `out` names the same file as one of `inputs` (after resolving the path;
/// hard links and symlinks count), or if its extension is not one of `extensions` (lower case,
/// with the dot; empty = any). `option` names the output in the message ("--out").
void check_output(const std::string& out, const std::vector<std::string>& inputs,
                  const char* option, const std::vector<std::string>& extensions = {});

}  // namespace psp::io
