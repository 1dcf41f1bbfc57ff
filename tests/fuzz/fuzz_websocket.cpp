// The WebSocket server's untrusted input: the opening handshake and the client frames that follow
// (issue 16). Every parse must be bounded: `used` never beyond the input, payloads within the cap.
#include <cstdlib>
#include <string>

#include "live/websocket.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string in(reinterpret_cast<const char*>(data), size);
  const psp::live::WsHandshake h = psp::live::parse_ws_handshake(in);
  if (h.status != psp::live::WsHandshake::incomplete && h.used > in.size()) std::abort();
  if (h.status == psp::live::WsHandshake::ok) {
    psp::live::websocket_accept_key(h.key);
    in.erase(0, h.used);
  }
  for (;;) {  // the frames, as the server reads them
    const psp::live::WsFrame f = psp::live::parse_ws_frame(in);
    if (f.status != psp::live::WsFrame::ok) break;
    if (f.used == 0 || f.used > in.size() || f.payload.size() > psp::live::kWsMaxPayload)
      std::abort();
    in.erase(0, f.used);
  }
  return 0;
}
