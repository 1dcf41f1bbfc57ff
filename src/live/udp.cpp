#include "live/udp.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/error.h"

namespace psp::live {

std::string Endpoint::describe() const {
  char host[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &addr.sin_addr, host, sizeof host);
  return std::string(host) + ":" + std::to_string(ntohs(addr.sin_port));
}

Endpoint parse_endpoint(const std::string& text, const char* what) {
  const size_t c = text.rfind(':');
  const std::string host = c == std::string::npos ? "127.0.0.1" : text.substr(0, c);
  const std::string port_s = c == std::string::npos ? text : text.substr(c + 1);
  Endpoint e;
  e.addr.sin_family = AF_INET;
  e.addr.sin_port = htons(std::uint16_t(parse_port(port_s, std::string(what) + " " + text, false)));
  const std::string h = host == "localhost" ? "127.0.0.1" : host;
  if (inet_pton(AF_INET, h.c_str(), &e.addr.sin_addr) != 1)
    throw Error(std::string(what) + " " + text + ": host: expected an IPv4 address, got '" + host + "'");
  return e;
}

int parse_port(const std::string& s, const std::string& what, bool allow_any) {
  char* end = nullptr;
  const long p = std::strtol(s.c_str(), &end, 10);
  const long lo = allow_any ? 0 : 1;
  if (s.empty() || *end != 0 || p < lo || p > 65535)
    throw Error(what + ": port: expected " + std::to_string(lo) + "-65535, got '" + s + "'");
  return int(p);
}

int tcp_listen(int port, const std::string& host, bool nonblocking, const std::string& what, int* bound) {
  const int fd = socket(AF_INET, SOCK_STREAM | (nonblocking ? SOCK_NONBLOCK : 0), 0);
  if (fd < 0) throw Error(what + ": socket: " + std::strerror(errno));
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1 || bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      listen(fd, 16) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    throw Error(what + ": cannot listen: " + why);
  }
  socklen_t n = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  *bound = ntohs(a.sin_port);
  return fd;
}

UdpSocket::UdpSocket() : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
  if (fd_ < 0) throw Error(std::string("UDP socket: ") + std::strerror(errno));
}

UdpSocket::UdpSocket(int port, const std::string& host) : UdpSocket() {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) throw Error("UDP bind: host: bad IPv4 address " + host);
  const int big = 4 << 20;  // room for bursts while a frame is being tracked
  setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  if (bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    fd_ = -1;
    throw Error("UDP port " + std::to_string(port) + ": cannot listen: " + why);
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) close(fd_);
}

UdpSocket::UdpSocket(UdpSocket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }

int UdpSocket::port() const {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
  return ntohs(a.sin_port);
}

std::size_t UdpSocket::receive(std::uint8_t* buf, std::size_t cap, double timeout_s, Endpoint* from) {
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, int(std::ceil(std::max(0.0, timeout_s) * 1000))) <= 0) return 0;
  sockaddr_in a{};
  socklen_t n = sizeof a;
  const ssize_t r = recvfrom(fd_, buf, cap, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&a), &n);
  if (r <= 0) return 0;
  if (from) from->addr = a;
  return std::size_t(r);
}

bool UdpSocket::send(const std::uint8_t* data, std::size_t size, const Endpoint& to) {
  return sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&to.addr), sizeof to.addr) == ssize_t(size);
}

}  // namespace psp::live
