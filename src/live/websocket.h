// A minimal WebSocket server (RFC 6455) for the browser viewer: text frames out, at most a few
// local clients, non-blocking (service() from the live loop, never waits). A client that cannot
// keep up loses frames (counted), never stalls the tracker. Handshake: SHA-1 + base64 of the key.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace psp::live {

/// SHA-1 digest (for the handshake) and base64; exposed for the RFC 6455 test vector.
std::array<std::uint8_t, 20> sha1(const std::string& data);
std::string base64(const std::uint8_t* data, std::size_t n);
std::string websocket_accept_key(const std::string& client_key);

/// The client's opening handshake at the start of `in` (pure, for the server and the fuzzer).
struct WsHandshake {
  enum Status { incomplete, no_key, ok } status = incomplete;
  std::string key;       // Sec-WebSocket-Key, spaces trimmed
  std::size_t used = 0;  // bytes of `in` the request took (ok, no_key)
};
WsHandshake parse_ws_handshake(const std::string& in);

/// One client frame at the start of `in`: RFC 6455 section 5.2 header, payload unmasked.
struct WsFrame {
  enum Status { incomplete, too_large, ok } status = incomplete;
  int opcode = 0;
  std::string payload;
  std::size_t used = 0;  // bytes of `in` the frame took (ok)
};
constexpr std::size_t kWsMaxPayload = 65536;  // a viewer only sends pings and closes
WsFrame parse_ws_frame(const std::string& in);

class WebSocketServer {
 public:
  /// Listens on host:port (port 0: any free one); `greeting` is sent to each client once it is
  /// connected (e.g. the skeleton), then every broadcast.
  explicit WebSocketServer(int port, const std::string& host = "127.0.0.1");
  ~WebSocketServer();
  WebSocketServer(const WebSocketServer&) = delete;
  WebSocketServer& operator=(const WebSocketServer&) = delete;

  void set_greeting(std::string text) { greeting_ = std::move(text); }
  /// Accepts connections, completes handshakes, answers pings and closes; never blocks.
  void service();
  /// Sends a text frame to every open client.
  void broadcast(const char* text, std::size_t n);
  int port() const { return port_; }
  int clients() const;
  long dropped_frames() const { return dropped_; }

 private:
  struct Client {
    int fd = -1;
    bool open = false;
    std::string in;      // the handshake request, then client frames being read
    double since_s = 0;  // accepted at (steady clock)
  };
  // Half-open connections must not lock viewers out (issue 16: ten of them did, with 8 slots and no
  // timeout): a handshake has kHandshakeS to complete, and a new connection takes the slot of the
  // oldest one still shaking hands when all kSlots are taken.
  static constexpr int kSlots = 16;
  static constexpr double kHandshakeS = 2.0;
  bool send_frame(Client& c, std::uint8_t opcode, const char* data, std::size_t n);
  void read_client(Client& c);
  void drop(Client& c);

  int listen_fd_ = -1, port_ = 0;
  std::vector<Client> clients_;
  std::vector<std::uint8_t> out_;
  std::string greeting_;
  long dropped_ = 0;
};

}  // namespace psp::live
