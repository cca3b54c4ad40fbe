// Serving a packaged stream over HTTP (`tempomesh serve`, docs/STREAMING.md):
// the files under one folder, with byte ranges read from disk, validators for
// caches, and nothing outside the folder ever reachable.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tempomesh {

/// One byte range of a file, inclusive (HTTP's `bytes=first-last`).
struct ByteRange {
  std::uint64_t first = 0, last = 0;
};

/// The ranges of a `Range` header value against a file of `size` bytes
/// (RFC 9110: `bytes=a-b`, `a-`, `-n`, comma-separated): empty when the header
/// is not a byte-range request this server honours (then the whole file is
/// sent), nullopt when no range is satisfiable (416). At most 16 ranges;
/// overlapping or more are treated as not honoured.
std::optional<std::vector<ByteRange>> parse_byte_ranges(std::string_view header, std::uint64_t size);

/// The relative path that the decoded request path `path` names, or nullopt: a path that is
/// not absolute, holds a NUL byte, a `..` or `.` segment, an empty segment or a backslash, or
/// is longer than 4096 bytes. "/" and a path ending in "/" name their folder's `index.html`.
std::optional<std::filesystem::path> request_relative_path(std::string_view path);

/// The file under `root` (a canonical folder) that the decoded request path
/// `path` names, or nullopt: a path that is not absolute, holds a NUL byte, a
/// `..` or `.` segment or a backslash, names a folder, or leads outside `root`
/// through a symbolic link. "/" names `root/index.html`.
std::optional<std::filesystem::path> resolve_request_path(const std::filesystem::path& root,
                                                          std::string_view path);

/// The media type a file is served with, by its extension.
std::string_view media_type(const std::filesystem::path& path);

/// Options for `PackageServer`.
struct ServeOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  ///< 0: any free port (`PackageServer::port` tells which).
  /// Connections served at once: a fixed pool of threads, each holding one connection while it
  /// is open (httplib's model); further connections wait for a free thread.
  std::size_t threads = 64;
  bool cors = false;                    ///< `Access-Control-Allow-Origin: *` on every answer.
  bool cross_origin_isolation = false;  ///< COOP `same-origin` and COEP `require-corp` (a player's threads).
  /// A connection that sends nothing for this long (seconds), within a request or between
  /// requests on a kept-alive connection, is closed and its thread freed.
  int read_timeout_s = 5;
  /// A second folder served behind the first (the web player's files): a path that names no
  /// file under the first folder is looked up here, with the same rules. None when empty.
  std::filesystem::path fallback;
  /// One line per request (an access log); none when empty.
  std::function<void(const std::string&)> log;
};

/// Serves the files under a folder until `stop`.
class PackageServer {
 public:
  /// Throws IoError when `root` is not a folder.
  PackageServer(const std::filesystem::path& root, const ServeOptions& options = {});
  ~PackageServer();
  PackageServer(const PackageServer&) = delete;
  PackageServer& operator=(const PackageServer&) = delete;

  /// Binds the port; throws IoError naming the host and port when it is taken.
  void bind();
  /// The bound port (after `bind`).
  [[nodiscard]] int port() const;
  /// Serves until `stop` (from another thread or a signal watcher). Binds first if needed.
  /// Returns at once when `stop` came first; a server runs once.
  void run();
  /// Makes `run` return, or return at once if it has not started; safe from any thread, also
  /// while `run` is starting. The server must outlive a `run` on another thread (join it).
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tempomesh
