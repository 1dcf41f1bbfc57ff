// ASF and AMC readers: the input is an ASF, then (after a line "#amc") an AMC for it
#include <string>

#include "core/error.h"
#include "core/text_reader.h"
#include "io/asf_amc.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  const size_t cut = all.find("\n#amc\n");
  try {
    const psp::io::AsfSkeleton asf =
        psp::io::read_asf(psp::TextFile::from_string("fuzz.asf", all.substr(0, cut)));
    if (cut != std::string::npos)
      psp::io::read_amc(psp::TextFile::from_string("fuzz.amc", all.substr(cut + 6)), asf);
  } catch (const psp::Error&) {
  }
  return 0;
}
