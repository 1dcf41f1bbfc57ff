// A UDP socket (IPv4) that owns its descriptor: bind to receive, send to an address, receive with
// a timeout. Errors at set-up (bad address, port in use) are psp::Error naming the endpoint.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace psp::net {

struct Endpoint {
  sockaddr_in addr{};
  std::string describe() const;  // "127.0.0.1:39539"
};
/// "HOST:PORT" or "PORT" (host 127.0.0.1); `what` names the option in errors.
Endpoint parse_endpoint(const std::string& text, const char* what);
/// A port number, 1-65535 (0 too when allow_any: "any free port"); errors start with `what`.
int parse_port(const std::string& text, const std::string& what, bool allow_any);

/// Which senders a listening socket accepts: IPv4 networks "a.b.c.d/n" (a bare address is /32);
/// empty = everyone. Sensors send over Wi-Fi, so the sources listen on every interface (as
/// SlimeVR does) and `--allow 192.168.1.0/24` keeps the rest of the network out.
struct AllowList {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> nets;  // (network, mask), host order
  bool allows(const Endpoint& e) const;
  std::string describe() const;  // "everyone" or "192.168.1.0/24, 10.0.0.7/32"
  /// "CIDR[,CIDR...]"; throws psp::Error starting with `what` on a bad entry.
  static AllowList parse(const std::string& spec, const std::string& what);
};

/// A listening TCP socket on host:port (0: any free port), SO_REUSEADDR; its descriptor, the
/// bound port in *bound. Throws psp::Error starting with `what` (e.g. "--ws 8765").
int tcp_listen(int port, const std::string& host, bool nonblocking, const std::string& what,
               int* bound);

class UdpSocket {
 public:
  UdpSocket();  // unbound (for sending)
  explicit UdpSocket(int port,
                     const std::string& host = "0.0.0.0");  // bound; port 0 = any free one
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;
  UdpSocket(UdpSocket&& o) noexcept;

  int port() const;  // the bound port
  /// Waits up to timeout_s; returns the datagram size, 0 on timeout. `from` gets the sender.
  /// Datagrams from senders the allow list refuses are dropped and counted.
  std::size_t receive(std::uint8_t* buf, std::size_t cap, double timeout_s,
                      Endpoint* from = nullptr);
  void set_allow(AllowList allow) { allow_ = std::move(allow); }
  const AllowList& allow() const { return allow_; }
  long refused() const { return refused_; }
  /// Returns false (never throws) if the datagram could not be sent (no receiver is not an error).
  bool send(const std::uint8_t* data, std::size_t size, const Endpoint& to);
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  AllowList allow_;
  long refused_ = 0;
};

}  // namespace psp::net
