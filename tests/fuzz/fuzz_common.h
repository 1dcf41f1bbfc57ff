// libFuzzer harness helpers (scripts/fuzz.sh): an input as a temporary file for the readers that
// take a path, and the rule every harness checks: psp::Error is the only way to refuse.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace psp::fuzz {

inline std::string temp_file(const std::uint8_t* data, std::size_t size, const char* ext) {
  const std::string path = "/tmp/psp-fuzz-" + std::to_string(getpid()) + ext;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f) {
    if (size) std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  return path;
}

}  // namespace psp::fuzz
