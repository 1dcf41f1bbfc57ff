// BVH reader: any bytes give a motion or psp::Error (a crash, hang or other exception is a finding)
#include <string>

#include "core/error.h"
#include "core/text_reader.h"
#include "io/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    psp::io::BvhReadParams p;
    p.max_frames = 20000;
    psp::io::read_bvh(psp::TextFile::from_string(
                          "fuzz.bvh", std::string(reinterpret_cast<const char*>(data), size)),
                      p);
  } catch (const psp::Error&) {
  }
  return 0;
}
