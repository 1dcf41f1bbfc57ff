// psp view's HTTP server: request paths that could leave the folder are refused, folders are not
// files, and a slow client does not hold up the others (issue 16).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "view/http_server.h"

namespace psp::view {
namespace {

TEST(HttpRequest, PathsThatCouldLeaveTheFolderAreRefused) {
  std::string p;
  EXPECT_EQ(parse_request_path("GET /viewer.js?v=2 HTTP/1.1\r\nHost: x\r\n\r\n", &p), 0);
  EXPECT_EQ(p, "/viewer.js");
  EXPECT_EQ(parse_request_path("GET / HTTP/1.1\r\n\r\n", &p), 0);
  EXPECT_EQ(p, "/");
  for (const char* bad : {"GET -npm/package.json HTTP/1.1\r\n\r\n", "GET /../x HTTP/1.1\r\n\r\n",
                          "GET //etc/passwd HTTP/1.1\r\n\r\n", "GET /a%2e%2e/b HTTP/1.1\r\n\r\n",
                          "GET /a\\b HTTP/1.1\r\n\r\n", "GET /x HTTP/1.1", "GET /x\r\n\r\n", ""})
    EXPECT_EQ(parse_request_path(bad, &p), 400) << bad;
  static const char kNul[] = "GET /a\0.html HTTP/1.1\r\n\r\n";
  EXPECT_EQ(parse_request_path(std::string(kNul, sizeof kNul - 1), &p), 400);  // a NUL
  EXPECT_EQ(parse_request_path("POST / HTTP/1.1\r\n\r\n", &p), 405);
}

int connect_to(int port) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(s);
    return -1;
  }
  return s;
}

std::string get(int port, const std::string& path) {
  const int s = connect_to(port);
  const std::string req = "GET " + path + " HTTP/1.1\r\nHost: localhost\r\n\r\n";
  ::send(s, req.data(), req.size(), MSG_NOSIGNAL);
  std::string out;
  char buf[4096];
  for (ssize_t k; (k = recv(s, buf, sizeof buf, 0)) > 0;) out.append(buf, size_t(k));
  close(s);
  return out;
}

TEST(HttpServer, FoldersAreNotFilesAndASlowClientHoldsUpNobody) {
  const std::string dir = ::testing::TempDir() + "/view_www";
  std::filesystem::create_directories(dir + "/sub");
  std::ofstream(dir + "/index.html") << "hello";
  HttpServer server(0);
  std::atomic<bool> stop{false};
  std::thread t([&] {
    server.serve(
        dir,
        [](const std::string&) {
          return HttpResponse{0, "", ""};
        },
        stop);
  });
  EXPECT_NE(get(server.port(), "/").find("200 OK"), std::string::npos);
  EXPECT_NE(get(server.port(), "/sub").find("404"),
            std::string::npos);  // a folder gave 200 with an empty body
  EXPECT_NE(get(server.port(), "-npm/package.json").find("400"), std::string::npos);
  // a client that trickles its request: others are served meanwhile, and it is cut off after 2 s
  const int slow = connect_to(server.port());
  ::send(slow, "GE", 2, MSG_NOSIGNAL);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(get(server.port(), "/index.html").find("hello"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.5);
  std::string answer;
  char buf[512];
  for (int i = 0; i < 8; ++i) {  // keep trickling: the deadline is for the whole request
    ::send(slow, "T", 1, MSG_NOSIGNAL);
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
  }
  for (ssize_t k; (k = recv(slow, buf, sizeof buf, MSG_DONTWAIT)) > 0;)
    answer.append(buf, size_t(k));
  EXPECT_NE(answer.find("400"), std::string::npos)
      << "the slow request was not cut off: " << answer;
  close(slow);
  stop = true;
  t.join();
}

}  // namespace
}  // namespace psp::view
