// The package server: byte ranges, paths that must not leave the folder, and a
// server on a free loopback port answering real requests (started and stopped here).
#include "tempomesh/serve/serve.h"

#include "tempomesh/core/error.h"

#include "support/shapes.h"

#include <gtest/gtest.h>
#include <httplib.h>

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
    std::ofstream(outside) << "do not serve";
    fs::create_symlink(outside, root / "escape.txt");
    fs::create_symlink(root / "r0/00000.tmv", root / "inside.tmv");
  }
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
  EXPECT_NE(log.front().find("GET /r0/00000.tmv\" 200"), std::string::npos) << log.front();
  EXPECT_THROW(PackageServer(f.root / "nothing"), IoError);
}

}  // namespace
}  // namespace tempomesh
