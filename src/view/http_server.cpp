#include "view/http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "core/error.h"
#include "net/udp.h"

namespace psp::view {

std::string mime_type(const std::string& p) {
  auto ends = [&](const char* e) {
    return p.size() >= std::strlen(e) &&
           p.compare(p.size() - std::strlen(e), std::strlen(e), e) == 0;
  };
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
  fd_ = net::tcp_listen(port, host, false, "--port " + std::to_string(port), &port_);
}

HttpServer::~HttpServer() {
  if (fd_ >= 0) close(fd_);
}

namespace {

void reply(int c, const HttpResponse& r) {
  const char* reason = r.status == 200   ? "OK"
                       : r.status == 404 ? "Not Found"
                       : r.status == 400 ? "Bad Request"
                       : r.status == 405 ? "Method Not Allowed"
                       : r.status == 503 ? "Service Unavailable"
                                         : "Error";
  std::ostringstream h;
  h << "HTTP/1.1 " << r.status << ' ' << reason << "\r\nContent-Type: " << r.content_type
    << "\r\nContent-Length: " << r.body.size()
    << "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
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
  const std::string file = dir + path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    return {404, "text/plain", "not found: " + path};  // folders too
  std::ifstream f(file, std::ios::binary);
  if (!f) return {404, "text/plain", "not found: " + path};
  std::ostringstream s;
  s << f.rdbuf();
  return {200, mime_type(path), s.str()};
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// one connection: the whole request within 2 s (a byte now and then does not extend it), answered
void handle(int c, const std::string& dir,
            const std::function<HttpResponse(const std::string&)>& handler, std::mutex& mu) {
  std::string req;
  char buf[4096];
  const double deadline = now_s() + 2.0;
  while (req.find("\r\n\r\n") == std::string::npos && req.size() < 16384) {
    const int left_ms = int((deadline - now_s()) * 1000);
    pollfd q{c, POLLIN, 0};
    if (left_ms <= 0 || poll(&q, 1, left_ms) <= 0) break;
    const ssize_t k = recv(c, buf, sizeof buf, 0);
    if (k <= 0) break;
    req.append(buf, size_t(k));
  }
  std::string path;
  const int status = parse_request_path(req, &path);
  if (status != 0) {
    reply(c, {status, "text/plain", status == 405 ? "GET only" : "bad request"});
  } else {
    HttpResponse r;
    {
      std::lock_guard<std::mutex> lock(mu);  // the handler builds and caches results: one at a time
      r = handler(path);
    }
    reply(c, r.status ? r : static_file(dir, path));
  }
  close(c);
}

}  // namespace

int parse_request_path(const std::string& req, std::string* path) {
  const size_t line_end = req.find("\r\n");
  if (line_end == std::string::npos) return 400;  // incomplete (timed out) or not HTTP
  const std::string line = req.substr(0, line_end);
  const size_t sp1 = line.find(' '), sp2 = sp1 == std::string::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp2 == std::string::npos || line.compare(sp2 + 1, 5, "HTTP/") != 0) return 400;
  if (line.compare(0, sp1, "GET") != 0) return 405;
  std::string p = line.substr(sp1 + 1, sp2 - sp1 - 1);
  const size_t q = p.find('?');
  if (q != std::string::npos) p.resize(q);
  // a path inside the folder: absolute, plain characters, no "..", no empty segment ("GET -npm/x"
  // read a sibling folder before, a NUL cut the path short)
  if (p.empty() || p[0] != '/' || p.find("..") != std::string::npos ||
      p.find("//") != std::string::npos)
    return 400;
  for (unsigned char ch : p)
    if (!(std::isalnum(ch) || ch == '/' || ch == '.' || ch == '_' || ch == '-')) return 400;
  *path = p;
  return 0;
}

void HttpServer::serve(const std::string& dir,
                       const std::function<HttpResponse(const std::string&)>& handler,
                       const std::atomic<bool>& stop) {
  // a thread per connection (at most kMaxClients), so a slow client delays nobody else
  constexpr int kMaxClients = 16;
  std::mutex mu;
  std::atomic<int> active{0};
  std::vector<std::thread> threads;
  while (!stop) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const int c = accept(fd_, nullptr, nullptr);
    if (c < 0) continue;
    if (active >= kMaxClients) {
      reply(c, {503, "text/plain", "busy"});
      close(c);
      continue;
    }
    ++active;
    threads.emplace_back([&, c] {
      handle(c, dir, handler, mu);
      --active;
    });
    if (threads.size() > 4 * kMaxClients) {  // join the finished ones now and then
      for (auto& t : threads) t.join();
      threads.clear();
    }
  }
  for (auto& t : threads) t.join();
}

}  // namespace psp::view
