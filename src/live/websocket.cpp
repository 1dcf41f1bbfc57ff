#include "live/websocket.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

#include "core/error.h"
#include "live/sensor_sample.h"
#include "net/udp.h"

namespace psp::live {

std::array<std::uint8_t, 20> sha1(const std::string& data) {
  std::uint32_t h[5] = {0x67452301, 0xEFCDAB89, 0x98BADCFE, 0x10325476, 0xC3D2E1F0};
  std::string m = data;
  const std::uint64_t bits = std::uint64_t(data.size()) * 8;
  m.push_back(char(0x80));
  while (m.size() % 64 != 56) m.push_back(0);
  for (int i = 7; i >= 0; --i) m.push_back(char(bits >> (8 * i)));
  auto rol = [](std::uint32_t v, int s) { return (v << s) | (v >> (32 - s)); };
  for (size_t off = 0; off < m.size(); off += 64) {
    std::uint32_t w[80];
    for (int i = 0; i < 16; ++i)
      w[i] = std::uint32_t(std::uint8_t(m[off + 4 * i])) << 24 |
             std::uint32_t(std::uint8_t(m[off + 4 * i + 1])) << 16 |
             std::uint32_t(std::uint8_t(m[off + 4 * i + 2])) << 8 |
             std::uint32_t(std::uint8_t(m[off + 4 * i + 3]));
    for (int i = 16; i < 80; ++i) w[i] = rol(w[i - 3] ^ w[i - 8] ^ w[i - 14] ^ w[i - 16], 1);
    std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4];
    for (int i = 0; i < 80; ++i) {
      std::uint32_t f, k;
      if (i < 20)
        f = (b & c) | (~b & d), k = 0x5A827999;
      else if (i < 40)
        f = b ^ c ^ d, k = 0x6ED9EBA1;
      else if (i < 60)
        f = (b & c) | (b & d) | (c & d), k = 0x8F1BBCDC;
      else
        f = b ^ c ^ d, k = 0xCA62C1D6;
      const std::uint32_t t = rol(a, 5) + f + e + k + w[i];
      e = d, d = c, c = rol(b, 30), b = a, a = t;
    }
    h[0] += a, h[1] += b, h[2] += c, h[3] += d, h[4] += e;
  }
  std::array<std::uint8_t, 20> out;
  for (int i = 0; i < 20; ++i) out[size_t(i)] = std::uint8_t(h[i / 4] >> (24 - 8 * (i % 4)));
  return out;
}

std::string base64(const std::uint8_t* d, std::size_t n) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string s;
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t v = std::uint32_t(d[i]) << 16 |
                            (i + 1 < n ? std::uint32_t(d[i + 1]) << 8 : 0) |
                            (i + 2 < n ? d[i + 2] : 0);
    s += t[(v >> 18) & 63], s += t[(v >> 12) & 63];
    s += i + 1 < n ? t[(v >> 6) & 63] : '=';
    s += i + 2 < n ? t[v & 63] : '=';
  }
  return s;
}

std::string websocket_accept_key(const std::string& key) {
  const auto h = sha1(key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11");  // RFC 6455 section 1.3
  return base64(h.data(), h.size());
}

WsHandshake parse_ws_handshake(const std::string& in) {
  WsHandshake hs;
  const size_t end = in.find("\r\n\r\n");
  if (end == std::string::npos) return hs;
  hs.used = end + 4;
  std::string lower = in.substr(0, end);
  for (char& ch : lower) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  const size_t k = lower.find("sec-websocket-key:");
  if (k == std::string::npos) {
    hs.status = WsHandshake::no_key;
    return hs;
  }
  const size_t v = k + 18, e = lower.find("\r\n", v);
  hs.key = in.substr(v, std::min(e, end) - v);
  while (!hs.key.empty() && (hs.key.front() == ' ' || hs.key.front() == '\t'))
    hs.key.erase(hs.key.begin());
  while (!hs.key.empty() && (hs.key.back() == ' ' || hs.key.back() == '\t')) hs.key.pop_back();
  hs.status = WsHandshake::ok;
  return hs;
}

WsFrame parse_ws_frame(const std::string& in) {
  WsFrame f;
  if (in.size() < 2) return f;
  const auto* b = reinterpret_cast<const std::uint8_t*>(in.data());
  f.opcode = b[0] & 15;
  std::uint64_t len = b[1] & 127;
  size_t h = 2;
  if (len == 126) {
    if (in.size() < 4) return f;
    len = std::uint64_t(b[2]) << 8 | b[3], h = 4;
  } else if (len == 127) {
    if (in.size() < 10) return f;
    len = 0;
    for (int i = 0; i < 8; ++i) len = len << 8 | b[2 + i];
    h = 10;
  }
  if (len > kWsMaxPayload) {
    f.status = WsFrame::too_large;
    return f;
  }
  const bool masked = b[1] & 128;
  const size_t data = h + (masked ? 4 : 0), total = data + size_t(len);
  if (in.size() < total) return f;
  f.payload = in.substr(data, size_t(len));
  if (masked)
    for (size_t i = 0; i < f.payload.size(); ++i) f.payload[i] = char(f.payload[i] ^ b[h + i % 4]);
  f.used = total;
  f.status = WsFrame::ok;
  return f;
}

WebSocketServer::WebSocketServer(int port, const std::string& host) {
  listen_fd_ = net::tcp_listen(port, host, true, "--ws " + std::to_string(port), &port_);
  clients_.reserve(8);
  out_.reserve(1 << 16);
}

WebSocketServer::~WebSocketServer() {
  for (auto& c : clients_)
    if (c.fd >= 0) close(c.fd);
  if (listen_fd_ >= 0) close(listen_fd_);
}

int WebSocketServer::clients() const {
  int n = 0;
  for (const auto& c : clients_) n += c.open;
  return n;
}

void WebSocketServer::drop(Client& c) {
  if (c.fd >= 0) close(c.fd);
  c.fd = -1;
  c.open = false;
  c.in.clear();
}

bool WebSocketServer::send_frame(Client& c, std::uint8_t opcode, const char* data, std::size_t n) {
  out_.clear();
  out_.push_back(std::uint8_t(0x80 | opcode));
  if (n < 126)
    out_.push_back(std::uint8_t(n));
  else if (n < 65536)
    out_.insert(out_.end(), {126, std::uint8_t(n >> 8), std::uint8_t(n)});
  else {
    out_.push_back(127);
    for (int i = 7; i >= 0; --i) out_.push_back(std::uint8_t(std::uint64_t(n) >> (8 * i)));
  }
  out_.insert(out_.end(), data, data + n);
  const ssize_t r = ::send(c.fd, out_.data(), out_.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  if (r == ssize_t(out_.size())) return true;
  if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
    ++dropped_;  // the client is behind: skip this frame for it
    return false;
  }
  drop(c);  // a partial write would corrupt the stream: close
  return false;
}

void WebSocketServer::read_client(Client& c) {
  char buf[4096];
  for (;;) {
    const ssize_t r = recv(c.fd, buf, sizeof buf, MSG_DONTWAIT);
    if (r == 0) return drop(c);
    if (r < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK) drop(c);
      return;
    }
    if (c.in.size() + size_t(r) > 65536) return drop(c);
    c.in.append(buf, size_t(r));
  }
}

void WebSocketServer::service() {
  for (;;) {  // new connections
    const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK);
    if (fd < 0) break;
    const double now = steady_seconds();
    Client* slot = nullptr;
    for (auto& c : clients_)
      if (c.fd < 0) slot = &c;
    if (!slot && int(clients_.size()) < kSlots) slot = &clients_.emplace_back();
    if (!slot)  // full: the oldest connection still shaking hands makes room
      for (auto& c : clients_)
        if (!c.open && (!slot || c.since_s < slot->since_s)) slot = &c;
    if (!slot) {
      close(fd);
      continue;
    }
    if (slot->fd >= 0) drop(*slot);
    *slot = Client{fd, false, {}, now};
  }
  const double now = steady_seconds();
  for (auto& c : clients_) {
    if (c.fd < 0) continue;
    if (!c.open && now - c.since_s > kHandshakeS) {
      drop(c);
      continue;
    }
    read_client(c);
    if (c.fd < 0) continue;
    if (!c.open) {
      const WsHandshake hs = parse_ws_handshake(c.in);
      if (hs.status == WsHandshake::incomplete) continue;
      if (hs.status == WsHandshake::no_key) {
        const char* msg = "HTTP/1.1 426 Upgrade Required\r\nContent-Length: 0\r\n\r\n";
        ::send(c.fd, msg, std::strlen(msg), MSG_NOSIGNAL);
        drop(c);
        continue;
      }
      const std::string resp =
          "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
          "Sec-WebSocket-Accept: " +
          websocket_accept_key(hs.key) + "\r\n\r\n";
      ::send(c.fd, resp.data(), resp.size(), MSG_NOSIGNAL);
      c.in.erase(0, hs.used);
      c.open = true;
      if (!greeting_.empty()) send_frame(c, 1, greeting_.data(), greeting_.size());
      continue;
    }
    // client frames (masked): answer ping, honour close, ignore the rest
    while (c.fd >= 0) {
      const WsFrame f = parse_ws_frame(c.in);
      if (f.status == WsFrame::incomplete) break;
      if (f.status == WsFrame::too_large) {
        drop(c);
        break;
      }
      c.in.erase(0, f.used);
      if (f.opcode == 8) {
        send_frame(c, 8, f.payload.data(), std::min<size_t>(f.payload.size(), 2));
        drop(c);
      } else if (f.opcode == 9) {
        send_frame(c, 10, f.payload.data(), f.payload.size());
      }
    }
  }
}

void WebSocketServer::broadcast(const char* text, std::size_t n) {
  for (auto& c : clients_)
    if (c.fd >= 0 && c.open) send_frame(c, 1, text, n);
}

}  // namespace psp::live
