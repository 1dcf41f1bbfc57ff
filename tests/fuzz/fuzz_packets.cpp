// network parsers: the native UDP protocol, SlimeVR packets and the viewer's HTTP request line
// (the first byte chooses; nothing may crash and every decode is bounded by the buffers)
#include <string>

#include "live/native_protocol.h"
#include "live/slimevr.h"
#include "view/http_server.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t* p = data + 1;
  const std::size_t n = size - 1;
  switch (data[0] % 3) {
    case 0: {
      psp::live::SensorSample out[64];
      int count = 0;
      std::uint32_t seq = 0;
      psp::live::decode_native(p, n, out, &count, &seq);
      break;
    }
    case 1: {
      psp::live::SlimeEvent ev[64];
      psp::live::parse_slimevr(p, n, ev, 64);
      break;
    }
    default: {
      std::string path;
      psp::view::parse_request_path(std::string(reinterpret_cast<const char*>(p), n), &path);
    }
  }
  return 0;
}
