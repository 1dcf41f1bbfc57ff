#include "net/udp.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/error.h"

namespace psp::net {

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
    throw Error(std::string(what) + " " + text + ": host: expected an IPv4 address, got '" + host +
                "'");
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

int tcp_listen(int port, const std::string& host, bool nonblocking, const std::string& what,
               int* bound) {
  const int fd = socket(AF_INET, SOCK_STREAM | (nonblocking ? SOCK_NONBLOCK : 0), 0);
  if (fd < 0) throw Error(what + ": socket: " + std::strerror(errno));
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1 ||
      bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(fd, 16) != 0) {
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
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw Error("UDP bind: host: bad IPv4 address " + host);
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

std::size_t UdpSocket::receive(std::uint8_t* buf, std::size_t cap, double timeout_s,
                               Endpoint* from) {
  for (double wait = timeout_s;; wait = 0) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, int(std::ceil(std::max(0.0, wait) * 1000))) <= 0) return 0;
    Endpoint e;
    socklen_t n = sizeof e.addr;
    const ssize_t r =
        recvfrom(fd_, buf, cap, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&e.addr), &n);
    if (r <= 0) return 0;
    if (!allow_.allows(e)) {  // not one of ours: dropped before any parsing
      ++refused_;
      continue;
    }
    if (from) *from = e;
    return std::size_t(r);
  }
}

bool AllowList::allows(const Endpoint& e) const {
  if (nets.empty()) return true;
  const std::uint32_t a = ntohl(e.addr.sin_addr.s_addr);
  for (const auto& [net, mask] : nets)
    if ((a & mask) == net) return true;
  return false;
}

std::string AllowList::describe() const {
  if (nets.empty()) return "everyone";
  std::string s;
  for (const auto& [net, mask] : nets) {
    in_addr a{htonl(net)};
    int bits = 0;
    for (std::uint32_t m = mask; m; m <<= 1) ++bits;
    s += (s.empty() ? "" : ", ") + std::string(inet_ntoa(a)) + "/" + std::to_string(bits);
  }
  return s;
}

AllowList AllowList::parse(const std::string& spec, const std::string& what) {
  AllowList l;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t comma = spec.find(',', start);
    if (comma == std::string::npos) comma = spec.size();
    const std::string item = spec.substr(start, comma - start);
    start = comma + 1;
    if (item.empty()) continue;
    const size_t slash = item.find('/');
    const std::string host = item.substr(0, slash);
    int bits = 32;
    if (slash != std::string::npos) {
      const std::string b = item.substr(slash + 1);
      if (b.empty() || b.size() > 2 || b.find_first_not_of("0123456789") != std::string::npos ||
          std::stoi(b) > 32)
        throw Error(what + ": '" + item + "': the prefix length must be 0-32");
      bits = std::stoi(b);
    }
    in_addr a{};
    if (inet_pton(AF_INET, host.c_str(), &a) != 1)
      throw Error(what + ": '" + item + "': not an IPv4 address");
    const std::uint32_t mask = bits == 0 ? 0 : ~std::uint32_t(0) << (32 - bits);
    l.nets.push_back({ntohl(a.s_addr) & mask, mask});
  }
  if (l.nets.empty()) throw Error(what + ": expected CIDR[,CIDR...], e.g. 192.168.1.0/24");
  return l;
}

bool UdpSocket::send(const std::uint8_t* data, std::size_t size, const Endpoint& to) {
  return sendto(fd_, data, size, 0, reinterpret_cast<const sockaddr*>(&to.addr), sizeof to.addr) ==
         ssize_t(size);
}

}  // namespace psp::net
