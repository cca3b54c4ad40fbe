// The package server: byte ranges, paths that must not leave the folder, and a
// server on a free loopback port answering real requests (started and stopped here).
#include "tempomesh/serve/serve.h"

#include "tempomesh/core/error.h"

#include "support/shapes.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

TEST(ByteRanges, WhatRfc9110Says) {
  using R = std::vector<ByteRange>;
  auto one = [](std::uint64_t a, std::uint64_t b) { return R{{a, b}}; };
  auto eq = [](const std::optional<R>& x, const R& y) {
    if (!x || x->size() != y.size()) return false;
    for (std::size_t i = 0; i < y.size(); ++i)
      if ((*x)[i].first != y[i].first || (*x)[i].last != y[i].last) return false;
    return true;
  };
  EXPECT_TRUE(eq(parse_byte_ranges("bytes=0-9", 100), one(0, 9)));
  EXPECT_TRUE(eq(parse_byte_ranges("bytes=90-", 100), one(90, 99)));
  EXPECT_TRUE(eq(parse_byte_ranges("bytes=-10", 100), one(90, 99)));
  EXPECT_TRUE(eq(parse_byte_ranges("bytes=-1000", 100), one(0, 99)));
  EXPECT_TRUE(eq(parse_byte_ranges("bytes=95-200", 100), one(95, 99)));
  EXPECT_TRUE(eq(parse_byte_ranges(" bytes=0-1, 5-6 ", 100), (R{{0, 1}, {5, 6}})));
  // Unsatisfiable: 416.
  EXPECT_FALSE(parse_byte_ranges("bytes=100-", 100));
  EXPECT_FALSE(parse_byte_ranges("bytes=-0", 100));
  EXPECT_FALSE(parse_byte_ranges("bytes=0-", 0));
  // Not honoured (the whole file): another unit, malformed, reversed, overlapping, too many, too long.
  for (const char* h : {"items=0-1", "bytes=a-b", "bytes=5", "bytes=5-1", "bytes=0-5,3-8", "bytes=--1",
                        "bytes=99999999999999999999-"}) {
    const auto r = parse_byte_ranges(h, 100);
    ASSERT_TRUE(r) << h;
    EXPECT_TRUE(r->empty()) << h;
  }
  std::string many = "bytes=";
  for (int i = 0; i < 17; ++i) many += std::to_string(2 * i) + "-" + std::to_string(2 * i) + ",";
  many.pop_back();
  EXPECT_TRUE(parse_byte_ranges(many, 100)->empty());
}

struct Folder {
  test::TempDir dir;
  fs::path root, outside;
  Folder() {
    root = fs::canonical(dir.path()) / "pkg";
    outside = fs::canonical(dir.path()) / "secret.txt";
    fs::create_directories(root / "r0");
    std::ofstream(root / "manifest.json") << R"({"format":"tempomesh-package"})";
    std::ofstream(root / "index.html") << "<!doctype html>";
    std::ofstream(root / "r0/00000.tmv") << "0123456789abcdefghij";
    std::ofstream(root / "empty.txt") << "";
    std::ofstream(outside) << "do not serve";
    fs::create_symlink(outside, root / "escape.txt");
    fs::create_symlink(root / "r0/00000.tmv", root / "inside.tmv");
  }
};

/// A raw connection to 127.0.0.1:port, for requests no client library would send.
class RawConnection {
 public:
  explicit RawConnection(int port) : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd_ < 0 || ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      if (fd_ >= 0) ::close(fd_);
      fd_ = -1;
    }
  }
  ~RawConnection() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  [[nodiscard]] bool connected() const { return fd_ >= 0; }
  bool send(std::string_view bytes) const {
    while (!bytes.empty()) {
      const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (n <= 0) return false;
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }
  /// What the server sends until it closes the connection or `seconds` pass.
  [[nodiscard]] std::string receive(double seconds, bool* closed = nullptr) const {
    std::string out;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    if (closed) *closed = false;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) return out;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return out;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        if (closed) *closed = true;
        return out;
      }
      out.append(buf, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_;
};

/// The status code of the first response in `bytes`, or 0.
int status_of(const std::string& bytes) {
  if (bytes.rfind("HTTP/1.1 ", 0) != 0 || bytes.size() < 12) return 0;
  return std::stoi(bytes.substr(9, 3));
}

/// A server on a free loopback port, run on a thread until the end of the scope.
struct RunningServer {
  PackageServer server;
  std::thread thread;
  RunningServer(const fs::path& root, const ServeOptions& o) : server(root, o) {
    server.bind();
    thread = std::thread([this] { server.run(); });
  }
  ~RunningServer() {
    server.stop();
    thread.join();
  }
  RunningServer(const RunningServer&) = delete;
  RunningServer& operator=(const RunningServer&) = delete;
  [[nodiscard]] int port() const { return server.port(); }
};

TEST(ResolveRequestPath, OnlyFilesUnderTheFolder) {
  const Folder f;
  EXPECT_EQ(resolve_request_path(f.root, "/manifest.json"), f.root / "manifest.json");
  EXPECT_EQ(resolve_request_path(f.root, "/r0/00000.tmv"), f.root / "r0/00000.tmv");
  EXPECT_EQ(resolve_request_path(f.root, "/"), f.root / "index.html");
  EXPECT_EQ(resolve_request_path(f.root, "/inside.tmv"),
            f.root / "r0/00000.tmv");  // a link that stays inside
  for (const char* bad : {"", "manifest.json", "/../secret.txt", "/r0/../manifest.json", "/./manifest.json",
                          "/r0//00000.tmv", "/r0", "/r0/", "/escape.txt", "/r0\\00000.tmv", "/nothing"})
    EXPECT_FALSE(resolve_request_path(f.root, bad)) << bad;
  EXPECT_FALSE(resolve_request_path(f.root, std::string_view("/manifest.json\0x", 16)));
  EXPECT_EQ(request_relative_path("/r0/00000.tmv"), fs::path("r0/00000.tmv"));
  EXPECT_EQ(request_relative_path("/"), fs::path("index.html"));
  EXPECT_EQ(request_relative_path("/player/"), fs::path("player/index.html"));
  EXPECT_FALSE(request_relative_path("/a/../b"));
  EXPECT_FALSE(resolve_request_path(f.root, "/" + std::string(5000, 'a')));
  // A sibling folder whose name starts with the root's is outside it.
  fs::create_directories(f.root.string() + "2");
  std::ofstream(f.root.string() + "2/x.txt") << "x";
  EXPECT_FALSE(resolve_request_path(f.root, "/../pkg2/x.txt"));
}

TEST(PackageServer, AnswersOnALoopbackPort) {
  const Folder f;
  ServeOptions o;
  o.port = 0;
  o.threads = 4;
  o.cors = true;
  o.cross_origin_isolation = true;
  std::vector<std::string> log;
  std::mutex log_mutex;
  o.log = [&](const std::string& line) {
    const std::lock_guard<std::mutex> lock(log_mutex);
    log.push_back(line);
  };
  PackageServer server(f.root, o);
  server.bind();
  ASSERT_GT(server.port(), 0);
  std::thread t([&] { server.run(); });
  httplib::Client c("127.0.0.1", server.port());
  c.set_read_timeout(5, 0);
  auto r = c.Get("/r0/00000.tmv");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, "0123456789abcdefghij");
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/octet-stream");
  EXPECT_EQ(r->get_header_value("Accept-Ranges"), "bytes");
  EXPECT_EQ(r->get_header_value("Access-Control-Allow-Origin"), "*");
  EXPECT_EQ(r->get_header_value("Cross-Origin-Embedder-Policy"), "require-corp");
  const std::string etag = r->get_header_value("ETag");
  EXPECT_FALSE(etag.empty());
  EXPECT_FALSE(r->get_header_value("Last-Modified").empty());
  // A range, from disk.
  r = c.Get("/r0/00000.tmv", {{"Range", "bytes=2-4"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 206);
  EXPECT_EQ(r->body, "234");
  EXPECT_EQ(r->get_header_value("Content-Range"), "bytes 2-4/20");
  r = c.Get("/r0/00000.tmv", {{"Range", "bytes=-3"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->body, "hij");
  r = c.Get("/r0/00000.tmv", {{"Range", "bytes=20-"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 416);
  EXPECT_EQ(r->get_header_value("Content-Range"), "bytes */20");
  // Validators.
  r = c.Get("/r0/00000.tmv", {{"If-None-Match", etag}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 304);
  r = c.Get("/manifest.json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  EXPECT_EQ(r->get_header_value("Cache-Control"), "no-cache");
  EXPECT_EQ(r->get_header_value("Cache-Control"), "no-cache");
  EXPECT_NE(r->get_header_value("Access-Control-Expose-Headers").find("Content-Range"), std::string::npos);
  // An empty file, at once (httplib 0.11 would wait forever on a provider of no bytes).
  r = c.Get("/empty.txt");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_TRUE(r->body.empty());
  EXPECT_EQ(r->get_header_value("Content-Length"), "0");
  // A range on a file that does not exist: the 404 whole, not cut to the range.
  r = c.Get("/nothing.tmv", {{"Range", "bytes=0-2"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 404);
  EXPECT_EQ(r->body, "not found\n");
  EXPECT_FALSE(r->has_header("Content-Range"));
  // A link that stays inside the folder is followed (an absolute one too).
  r = c.Get("/inside.tmv");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, "0123456789abcdefghij");
  // Nothing outside the folder, no listings.
  for (const char* bad : {"/../secret.txt", "/%2e%2e/secret.txt", "/escape.txt", "/r0/", "/r0", "/%00"}) {
    r = c.Get(bad);
    ASSERT_TRUE(r) << bad;
    EXPECT_EQ(r->status, 404) << bad;
    EXPECT_EQ(r->body.find("do not serve"), std::string::npos) << bad;
  }
  // The port is taken: a second server says so.
  ServeOptions same = o;
  same.port = server.port();
  PackageServer second(f.root, same);
  try {
    second.bind();
    ADD_FAILURE() << "bound a taken port";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(server.port())), std::string::npos) << e.what();
  }
  server.stop();
  t.join();
  const std::lock_guard<std::mutex> lock(log_mutex);
  EXPECT_GE(log.size(), 10u);
  // Logged after each answer, by the thread that served it: in any order.
  EXPECT_TRUE(std::any_of(log.begin(), log.end(), [](const std::string& line) {
    return line.find("GET /r0/00000.tmv\" 200") != std::string::npos;
  })) << log.front();
  EXPECT_THROW(PackageServer(f.root / "nothing"), IoError);
}

TEST(PackageServer, HostileRequestsAreAnsweredAndTheServerStaysUp) {
  const Folder f;
  ServeOptions o;
  o.port = 0;
  o.threads = 4;
  o.read_timeout_s = 1;  // a request the server waits on for more is dropped after this
  RunningServer s(f.root, o);
  auto ask = [&](const std::string& request, bool* closed = nullptr) {
    const RawConnection c(s.port());
    EXPECT_TRUE(c.connected());
    c.send(request);
    return c.receive(5.0, closed);
  };
  auto get = [&](const std::string& target, const std::string& headers = {}) {
    return ask("GET " + target + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n" + headers + "\r\n");
  };
  auto still_serving = [&] {
    const std::string r = get("/r0/00000.tmv");
    EXPECT_EQ(status_of(r), 200) << r.substr(0, 200);
    EXPECT_NE(r.find("0123456789abcdefghij"), std::string::npos);
  };
  // Paths out of the folder, in every spelling.
  for (const char* target :
       {"/../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E%2Fsecret.txt", "/r0/%2e%2e/%2e%2e/secret.txt",
        "/..%2fsecret.txt", "//etc/passwd", "/etc/passwd", "/escape.txt", "/manifest.json%00.txt", "/r0/",
        "/r0", "http://x/../secret.txt", "*"}) {
    const std::string r = get(target);
    const int status = status_of(r);
    EXPECT_TRUE(status == 404 || status == 400) << target << ": " << r.substr(0, 100);
    EXPECT_EQ(r.find("do not serve"), std::string::npos) << target;
  }
  still_serving();
  // A NUL byte in the request line, a request line that is not HTTP, an over-long URL and header.
  bool closed = false;
  std::string r = ask(std::string("GET /manifest.json\0 HTTP/1.1\r\nHost: x\r\n\r\n", 40), &closed);
  EXPECT_TRUE(status_of(r) == 400 || status_of(r) == 404 || (r.empty() && closed)) << r.substr(0, 100);
  r = ask("\x16\x03\x01garbage\r\n\r\n", &closed);
  EXPECT_TRUE(status_of(r) == 400 || (r.empty() && closed)) << r.substr(0, 100);
  r = get("/" + std::string(20000, 'a'));
  EXPECT_EQ(status_of(r), 414) << r.substr(0, 100);
  r = get("/manifest.json", "X-Long: " + std::string(20000, 'b') + "\r\n");
  EXPECT_TRUE(status_of(r) == 400 || status_of(r) == 431 || (r.empty() && closed)) << r.substr(0, 100);
  std::string many_headers;
  for (int i = 0; i < 2000; ++i) many_headers += fmt::format("X-{}: {}\r\n", i, i);
  r = get("/manifest.json", many_headers);
  EXPECT_EQ(status_of(r), 431) << r.substr(0, 100);
  still_serving();
  // Range headers: overlapping and several ranges are ignored (the whole file); unsatisfiable
  // ones are 416, and so are those httplib cannot parse (it answers before the handler runs).
  for (const char* h : {"bytes=0-5,3-8", "bytes=0-5,0-5", "bytes=-5,10-", "bytes=0-1,5-6"}) {
    r = get("/r0/00000.tmv", std::string("Range: ") + h + "\r\n");
    EXPECT_EQ(status_of(r), 200) << h << ": " << r.substr(0, 100);
    EXPECT_NE(r.find("0123456789abcdefghij"), std::string::npos) << h;
  }
  for (const char* h : {"items=0-1", "bytes=a-b", "bytes=5-1", "bytes=--1", "bytes=99999999999999999999-",
                        "bytes=5", "bytes=30-40"}) {
    r = get("/r0/00000.tmv", std::string("Range: ") + h + "\r\n");
    const int status = status_of(r);
    EXPECT_TRUE(status == 200 || status == 416) << h << ": " << r.substr(0, 100);
    if (status == 200) {
      EXPECT_NE(r.find("0123456789abcdefghij"), std::string::npos) << h;
    }
  }
  r = get("/r0/00000.tmv", "Range: bytes=30-40\r\n");
  EXPECT_EQ(status_of(r), 416);
  r = get("/r0/00000.tmv", "Range: bytes=18-\r\n");
  EXPECT_EQ(status_of(r), 206);
  EXPECT_NE(r.find("Content-Range: bytes 18-19/20\r\n"), std::string::npos) << r;
  EXPECT_EQ(r.substr(r.size() - 4), "\r\nij");
  // Methods other than GET, HEAD and OPTIONS write nothing.
  r = ask("POST /manifest.json HTTP/1.1\r\nHost: x\r\nContent-Length: 3\r\nConnection: close\r\n\r\nabc");
  EXPECT_GE(status_of(r), 400) << r.substr(0, 100);
  r = ask("HEAD /r0/00000.tmv HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(status_of(r), 200);
  EXPECT_EQ(r.find("0123456789"), std::string::npos);  // no body
  still_serving();
}

TEST(PackageServer, AStopBeforeOrWhileRunStartsEndsIt) {
  const Folder f;
  ServeOptions o;
  o.port = 0;
  o.threads = 2;
  {
    PackageServer server(f.root, o);
    server.stop();
    server.run();  // returns at once
  }
  for (int i = 0; i < 20; ++i) {
    PackageServer server(f.root, o);
    server.bind();
    std::thread t([&] { server.run(); });
    if (i % 2 == 1) std::this_thread::sleep_for(std::chrono::milliseconds(i));
    server.stop();  // before, while or after run starts listening
    t.join();
  }
}

TEST(PackageServer, IdleConnectionsAreDroppedAndTheNextRequestServed) {
  const Folder f;
  ServeOptions o;
  o.port = 0;
  o.threads = 4;
  o.read_timeout_s = 1;
  RunningServer s(f.root, o);
  // Three times more silent or half-sent requests (slowloris) than the server has threads.
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 12; ++i) {
    idle.push_back(std::make_unique<RawConnection>(s.port()));
    ASSERT_TRUE(idle.back()->connected());
    if (i % 2 == 1) idle.back()->send("GET /manifest.json HTTP/1.1\r\nHost: x\r\nX-Slow: ");
  }
  const auto start = std::chrono::steady_clock::now();
  httplib::Client c("127.0.0.1", s.port());
  c.set_read_timeout(20, 0);
  c.set_connection_timeout(20, 0);
  const auto r = c.Get("/r0/00000.tmv");
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  // Each thread drops a silent connection after the read timeout: 12 on 4 threads, 3 rounds of 1 s.
  EXPECT_LT(waited, 8.0);
  // Every idle connection was closed by the server (none answered with a file).
  for (const auto& conn : idle) {
    bool closed = false;
    const std::string got = conn->receive(5.0, &closed);
    EXPECT_TRUE(closed);
    EXPECT_EQ(got.find("tempomesh-package"), std::string::npos);
  }
}

}  // namespace
}  // namespace tempomesh
