#include "view/http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "live/udp.h"

namespace psp::view {

std::string mime_type(const std::string& p) {
  auto ends = [&](const char* e) { return p.size() >= std::strlen(e) && p.compare(p.size() - std::strlen(e), std::strlen(e), e) == 0; };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js") || ends(".mjs")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".json")) return "application/json";
  if (ends(".glb")) return "model/gltf-binary";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

HttpServer::HttpServer(int port, const std::string& host) {
  fd_ = live::tcp_listen(port, host, false, "--port " + std::to_string(port), &port_);
}

HttpServer::~HttpServer() {
  if (fd_ >= 0) close(fd_);
}

namespace {

void reply(int c, const HttpResponse& r) {
  const char* reason = r.status == 200 ? "OK" : r.status == 404 ? "Not Found" : r.status == 400 ? "Bad Request" : "Error";
  std::ostringstream h;
  h << "HTTP/1.1 " << r.status << ' ' << reason << "\r\nContent-Type: " << r.content_type
    << "\r\nContent-Length: " << r.body.size() << "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
  const std::string head = h.str();
  for (const std::string* part : {&head, &r.body}) {
    size_t sent = 0;
    while (sent < part->size()) {
      const ssize_t k = ::send(c, part->data() + sent, part->size() - sent, MSG_NOSIGNAL);
      if (k <= 0) return;
      sent += size_t(k);
    }
  }
}

HttpResponse static_file(const std::string& dir, std::string path) {
  if (path == "/") path = "/index.html";
  if (path.find("..") != std::string::npos) return {400, "text/plain", "bad path"};
  std::ifstream f(dir + path, std::ios::binary);
  if (!f) return {404, "text/plain", "not found: " + path};
  std::ostringstream s;
  s << f.rdbuf();
  return {200, mime_type(path), s.str()};
}

}  // namespace

void HttpServer::serve(const std::string& dir, const std::function<HttpResponse(const std::string&)>& handler,
                       const std::atomic<bool>& stop) {
  while (!stop) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const int c = accept(fd_, nullptr, nullptr);
    if (c < 0) continue;
    std::string req;
    char buf[4096];
    while (req.find("\r\n\r\n") == std::string::npos && req.size() < 16384) {
      pollfd q{c, POLLIN, 0};
      if (poll(&q, 1, 2000) <= 0) break;
      const ssize_t k = recv(c, buf, sizeof buf, 0);
      if (k <= 0) break;
      req.append(buf, size_t(k));
    }
    const size_t sp1 = req.find(' '), sp2 = sp1 == std::string::npos ? sp1 : req.find(' ', sp1 + 1);
    if (sp2 == std::string::npos || req.compare(0, sp1, "GET") != 0) {
      reply(c, {400, "text/plain", "GET only"});
    } else {
      std::string path = req.substr(sp1 + 1, sp2 - sp1 - 1);
      const size_t q = path.find('?');
      if (q != std::string::npos) path.resize(q);
      HttpResponse r = handler(path);
      reply(c, r.status ? r : static_file(dir, path));
    }
    close(c);
  }
}

}  // namespace psp::view
