// A small HTTP/1.1 server for `psp view` on localhost: GET only, one request per connection, a
// thread per connection (at most 16; the handler runs one at a time), 2 s for the whole request.
// Static files come from a folder (no path may leave it); everything else goes to a handler.
#pragma once

#include <atomic>
#include <functional>
#include <string>

namespace psp::view {

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/octet-stream";
  std::string body;
};

/// The path of a request ("GET /a/b.glb?x HTTP/1.1\r\n..."): 0 and *path set, or the HTTP status to
/// answer (400 malformed or a path that could leave the folder, 405 not GET).
int parse_request_path(const std::string& request, std::string* path);

/// The MIME type of a file name by its extension.
std::string mime_type(const std::string& path);

class HttpServer {
 public:
  /// Listens on host:port (port 0: any free one); throws psp::Error naming the port.
  HttpServer(int port, const std::string& host = "127.0.0.1");
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;
  int port() const { return port_; }
  /// Serves until *stop: `handler(path)` first (return status 0 to decline), then files under
  /// static_dir ("/" = index.html).
  void serve(const std::string& static_dir,
             const std::function<HttpResponse(const std::string&)>& handler,
             const std::atomic<bool>& stop);

 private:
  int fd_ = -1, port_ = 0;
};

}  // namespace psp::view
