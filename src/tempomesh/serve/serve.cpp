#include "tempomesh/serve/serve.h"

#include "tempomesh/core/error.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>
#include <httplib.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>

namespace tempomesh {

std::optional<std::vector<ByteRange>> parse_byte_ranges(std::string_view header, std::uint64_t size) {
  std::vector<ByteRange> out;
  auto trim = [](std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
  };
  header = trim(header);
  if (header.substr(0, 6) != "bytes=") return out;  // another unit: not honoured, the whole file
  header.remove_prefix(6);
  // A number of at most 19 digits (no overflow of 64 bits), or nullopt.
  auto number = [](std::string_view s) -> std::optional<std::uint64_t> {
    if (s.empty() || s.size() > 19) return std::nullopt;
    std::uint64_t v = 0;
    for (const char c : s) {
      if (c < '0' || c > '9') return std::nullopt;
      v = v * 10 + static_cast<std::uint64_t>(c - '0');
    }
    return v;
  };
  bool any_satisfiable = false;
  std::size_t count = 0;
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    const std::string_view spec = trim(header.substr(0, comma));
    header = comma == std::string_view::npos ? std::string_view() : header.substr(comma + 1);
    if (++count > 16) return std::vector<ByteRange>{};  // too many: not honoured
    const std::size_t dash = spec.find('-');
    if (dash == std::string_view::npos) return std::vector<ByteRange>{};  // malformed: not honoured
    const std::string_view a = spec.substr(0, dash), b = spec.substr(dash + 1);
    ByteRange r;
    if (a.empty()) {  // the last n bytes
      const auto n = number(b);
      if (!n) return std::vector<ByteRange>{};
      if (*n == 0 || size == 0) continue;  // unsatisfiable
      r.first = size - std::min(*n, size);
      r.last = size - 1;
    } else {
      const auto first = number(a);
      if (!first) return std::vector<ByteRange>{};
      std::uint64_t last = size == 0 ? 0 : size - 1;
      if (!b.empty()) {
        const auto l = number(b);
        if (!l || *l < *first) return std::vector<ByteRange>{};
        last = std::min(*l, last);
      }
      if (*first >= size) continue;  // unsatisfiable
      r.first = *first;
      r.last = last;
    }
    any_satisfiable = true;
    out.push_back(r);
  }
  if (!any_satisfiable) return std::nullopt;
  // Overlapping ranges are not honoured (the whole file), as RFC 9110 allows.
  std::vector<ByteRange> sorted = out;
  std::sort(sorted.begin(), sorted.end(),
            [](const ByteRange& x, const ByteRange& y) { return x.first < y.first; });
  for (std::size_t i = 1; i < sorted.size(); ++i)
    if (sorted[i].first <= sorted[i - 1].last) return std::vector<ByteRange>{};
  return out;
}

std::optional<std::filesystem::path> resolve_request_path(const std::filesystem::path& root,
                                                          std::string_view path) {
  if (path.empty() || path.front() != '/' || path.size() > 4096) return std::nullopt;
  if (path.find('\0') != std::string_view::npos || path.find('\\') != std::string_view::npos)
    return std::nullopt;
  std::filesystem::path rel;
  std::string_view rest = path.substr(1);
  while (!rest.empty()) {
    const std::size_t slash = rest.find('/');
    const std::string_view part = rest.substr(0, slash);
    rest = slash == std::string_view::npos ? std::string_view() : rest.substr(slash + 1);
    if (part.empty()) {
      if (rest.empty()) break;  // a trailing slash
      return std::nullopt;      // "//"
    }
    if (part == "." || part == "..") return std::nullopt;
    rel /= std::string(part);
  }
  if (rel.empty() || path.back() == '/') rel /= "index.html";
  std::error_code ec;
  const std::filesystem::path file = std::filesystem::canonical(root / rel, ec);  // symbolic links resolved
  if (ec) return std::nullopt;
  // Inside root, component by component (not a string prefix: /srv/pkg2 is not in /srv/pkg).
  auto r = root.begin();
  auto f = file.begin();
  for (; r != root.end(); ++r, ++f)
    if (f == file.end() || *r != *f) return std::nullopt;
  if (!std::filesystem::is_regular_file(file, ec)) return std::nullopt;
  return file;
}

std::string_view media_type(const std::filesystem::path& path) {
  const std::string e = path.extension().string();
  if (e == ".json") return "application/json";
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".wasm") return "application/wasm";
  if (e == ".png") return "image/png";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".txt" || e == ".md") return "text/plain; charset=utf-8";
  return "application/octet-stream";  // .tmv, .tmt and the rest
}

namespace {

/// An HTTP date (RFC 9110, IMF-fixdate).
std::string http_date(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%a, %d %b %Y %H:%M:%S GMT", &tm);
  return buf;
}

}  // namespace

struct PackageServer::Impl {
  std::filesystem::path root;
  ServeOptions options;
  httplib::Server server;
  int port = -1;
};

PackageServer::PackageServer(const std::filesystem::path& root, const ServeOptions& options)
    : impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  impl_->root = std::filesystem::canonical(root, ec);
  if (ec || !std::filesystem::is_directory(impl_->root))
    throw IoError(fmt::format("{}: not a folder to serve", root.string()));
  impl_->options = options;
  Impl& s = *impl_;
  const std::size_t threads = std::clamp<std::size_t>(options.threads, 1, 256);
  s.server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  s.server.set_read_timeout(options.read_timeout_s, 0);
  s.server.set_write_timeout(options.read_timeout_s, 0);
  s.server.set_keep_alive_max_count(100);
  s.server.set_payload_max_length(1 << 16);  // requests carry no bodies here
  // SO_REUSEADDR (a restart right after a stop binds again), not httplib's default SO_REUSEPORT as
  // well: with it a second server would share a port that is taken instead of being told.
  s.server.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  if (options.log) {
    s.server.set_logger([log = options.log](const httplib::Request& req, const httplib::Response& res) {
      log(fmt::format("{} \"{} {}\" {} {}", req.remote_addr, req.method, req.path, res.status,
                      res.get_header_value("Content-Length")));
    });
  }
  auto common = [&s](httplib::Response& res) {
    if (s.options.cors) res.set_header("Access-Control-Allow-Origin", "*");
    if (s.options.cross_origin_isolation) {
      res.set_header("Cross-Origin-Opener-Policy", "same-origin");
      res.set_header("Cross-Origin-Embedder-Policy", "require-corp");
      res.set_header("Cross-Origin-Resource-Policy", "same-origin");
    }
  };
  s.server.Get(".*", [&s, common](const httplib::Request& req, httplib::Response& res) {
    common(res);
    const std::optional<std::filesystem::path> file = resolve_request_path(s.root, req.path);
    if (!file) {
      res.status = 404;
      res.set_content("not found\n", "text/plain");
      return;
    }
    struct stat st {};
    const int fd = ::open(file->c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      if (fd >= 0) ::close(fd);
      res.status = 404;
      res.set_content("not found\n", "text/plain");
      return;
    }
    const auto size = static_cast<std::uint64_t>(st.st_size);
    const std::string etag = fmt::format("\"{:x}-{:x}\"", size,
                                         static_cast<std::uint64_t>(st.st_mtim.tv_sec) * 1000000000ull +
                                             static_cast<std::uint64_t>(st.st_mtim.tv_nsec));
    res.set_header("ETag", etag);
    res.set_header("Last-Modified", http_date(st.st_mtim.tv_sec));
    res.set_header("Accept-Ranges", "bytes");
    // The manifest may change when the package is written again; a segment file with it.
    res.set_header("Cache-Control",
                   file->filename() == "manifest.json" ? "no-cache" : "public, max-age=3600");
    if (req.get_header_value("If-None-Match") == etag) {
      ::close(fd);
      res.status = 304;
      return;
    }
    if (req.has_header("Range")) {
      const auto ranges = parse_byte_ranges(req.get_header_value("Range"), size);
      if (!ranges) {
        ::close(fd);
        res.status = 416;
        res.set_header("Content-Range", fmt::format("bytes */{}", size));
        return;
      }
    }
    // The file from disk in pieces (httplib cuts the ranges out of it).
    res.set_content_provider(
        static_cast<std::size_t>(size), std::string(media_type(*file)),
        [fd](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
          char buf[1 << 16];
          while (length > 0) {
            const ssize_t n = ::pread(fd, buf, std::min(length, sizeof buf), static_cast<off_t>(offset));
            if (n <= 0) return false;
            if (!sink.write(buf, static_cast<std::size_t>(n))) return false;
            offset += static_cast<std::size_t>(n);
            length -= static_cast<std::size_t>(n);
          }
          return true;
        },
        [fd](bool) { ::close(fd); });
  });
  s.server.Options(".*", [&s, common](const httplib::Request&, httplib::Response& res) {
    common(res);
    if (s.options.cors) {
      res.set_header("Access-Control-Allow-Methods", "GET, HEAD, OPTIONS");
      res.set_header("Access-Control-Allow-Headers", "Range");
      res.set_header("Access-Control-Expose-Headers", "Content-Range, Content-Length, ETag");
    }
    res.status = 204;
  });
}

PackageServer::~PackageServer() { stop(); }

void PackageServer::bind() {
  Impl& s = *impl_;
  if (s.port >= 0) return;
  if (s.options.port == 0) {
    s.port = s.server.bind_to_any_port(s.options.host);
  } else if (s.server.bind_to_port(s.options.host, s.options.port)) {
    s.port = s.options.port;
  }
  if (s.port <= 0) {
    s.port = -1;
    throw IoError(
        fmt::format("{}:{}: cannot listen there (the port is taken, or the address is not this "
                    "machine's)",
                    s.options.host, s.options.port));
  }
}

int PackageServer::port() const { return impl_->port; }

void PackageServer::run() {
  bind();
  impl_->server.listen_after_bind();
}

void PackageServer::stop() {
  if (impl_) impl_->server.stop();
}

}  // namespace tempomesh
