#include "tempomesh/serve/serve.h"

#include "tempomesh/core/error.h"

#include <fcntl.h>
#include <linux/openat2.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <fmt/format.h>
#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <thread>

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

std::optional<std::filesystem::path> request_relative_path(std::string_view path) {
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
  return rel;
}

std::optional<std::filesystem::path> resolve_request_path(const std::filesystem::path& root,
                                                          std::string_view path) {
  const std::optional<std::filesystem::path> rel = request_relative_path(path);
  if (!rel) return std::nullopt;
  std::error_code ec;
  const std::filesystem::path file = std::filesystem::canonical(root / *rel, ec);  // symbolic links resolved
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

constexpr std::size_t kMaxHeaders = 100;

/// A regular file under the folder open as `root_fd`, named by the request path `path`, open
/// for reading; -1 when there is none. openat2's RESOLVE_BENEATH has the kernel refuse every
/// step out of the folder (`..`, absolute symbolic links, links that lead out), in the same
/// call that opens the file (no window between a check and the open, and no readlink per
/// component); where the kernel lacks it (before Linux 5.6) or refuses an absolute link,
/// resolve_request_path's check. `st` receives the open file's status.
int open_beneath(int root_fd, const std::filesystem::path& root, const std::filesystem::path& rel,
                 std::string_view path, struct stat& st) {
  int fd = -1;
#ifdef SYS_openat2
  open_how how{};
  how.flags = O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK;  // never block on a FIFO
  how.resolve = RESOLVE_BENEATH | RESOLVE_NO_MAGICLINKS;
  fd = static_cast<int>(::syscall(SYS_openat2, root_fd, rel.c_str(), &how, sizeof how));
  // EXDEV: a step the kernel would not take beneath the folder, as an absolute symbolic link
  // (RESOLVE_BENEATH refuses them all, also those that point inside): checked as below.
  // EPERM: a sandbox (seccomp) that refuses the call itself.
  if (fd < 0 && errno != ENOSYS && errno != EXDEV && errno != EPERM) return -1;
#endif
  if (fd < 0) {
    const std::optional<std::filesystem::path> file = resolve_request_path(root, path);
    if (!file) return -1;
    struct stat checked {};
    if (::stat(file->c_str(), &checked) != 0) return -1;
    fd = ::open(file->c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
    // The file opened is the one checked (not one swapped into the path in between).
    if (fd >= 0 && (::fstat(fd, &st) != 0 || st.st_dev != checked.st_dev || st.st_ino != checked.st_ino)) {
      ::close(fd);
      return -1;
    }
  }
  if (fd >= 0 && (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))) {
    ::close(fd);
    fd = -1;
  }
  return fd;
}

/// An open file, closed with the answer that sends it.
struct OpenFile {
  int fd;
  explicit OpenFile(int file) : fd(file) {}
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
  ~OpenFile() { ::close(fd); }
};

/// `text` for a log line: bytes outside printable ASCII, quotes and backslashes as \xHH (a
/// decoded request path may hold line breaks or terminal escapes).
std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7f || c == '"' || c == '\\')
      out += fmt::format("\\x{:02x}", u);
    else
      out += c;
  }
  return out;
}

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
  int root_fd = -1;
  std::filesystem::path fallback;  // canonical, or empty
  int fallback_fd = -1;
  ServeOptions options;
  httplib::Server server;
  int port = -1;
  std::atomic<bool> running{false}, stop_requested{false};
};

namespace {

/// A folder to serve: its canonical path into `canonical` and an open descriptor (the base
/// of open_beneath). Throws IoError naming `path`.
int open_folder(const std::filesystem::path& path, std::filesystem::path& canonical) {
  std::error_code ec;
  canonical = std::filesystem::canonical(path, ec);
  if (ec || !std::filesystem::is_directory(canonical))
    throw IoError(fmt::format("{}: not a folder to serve", path.string()));
  const int fd = ::open(canonical.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw IoError(fmt::format("{}: cannot open ({})", path.string(), std::strerror(errno)));
  return fd;
}

}  // namespace

PackageServer::PackageServer(const std::filesystem::path& root, const ServeOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->root_fd = open_folder(root, impl_->root);
  if (!options.fallback.empty()) impl_->fallback_fd = open_folder(options.fallback, impl_->fallback);
  impl_->options = options;
  Impl& s = *impl_;
  const std::size_t threads = std::clamp<std::size_t>(options.threads, 1, 256);
  s.server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  s.server.set_read_timeout(options.read_timeout_s, 0);
  s.server.set_write_timeout(options.read_timeout_s, 0);
  s.server.set_keep_alive_timeout(options.read_timeout_s);
  s.server.set_keep_alive_max_count(1000);   // as nginx's keepalive_requests
  s.server.set_payload_max_length(1 << 16);  // requests carry no bodies here
  // SO_REUSEADDR (a restart right after a stop binds again), not httplib's default SO_REUSEPORT as
  // well: with it a second server would share a port that is taken instead of being told.
  // TCP_NODELAY, inherited by every accepted connection: httplib sends an answer's headers and
  // its body in separate writes, and with Nagle's algorithm the body waits for the client's
  // delayed ACK of the headers (40 ms a request on Linux).
  s.server.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);
  });
  if (options.log) {
    s.server.set_logger([log = options.log](const httplib::Request& req, const httplib::Response& res) {
      log(fmt::format("{} \"{} {}\" {} {}", req.remote_addr, printable(req.method), printable(req.path),
                      res.status, res.get_header_value("Content-Length")));
    });
  }
  auto common = [&s](httplib::Response& res) {
    if (s.options.cors) {
      res.set_header("Access-Control-Allow-Origin", "*");
      // On every answer, not only a preflight's: a simple GET is not preflighted, and a player
      // reads Content-Range and ETag from the answer itself.
      res.set_header("Access-Control-Expose-Headers", "Content-Range, Content-Length, ETag");
    }
    if (s.options.cross_origin_isolation) {
      res.set_header("Cross-Origin-Opener-Policy", "same-origin");
      res.set_header("Cross-Origin-Embedder-Policy", "require-corp");
      res.set_header("Cross-Origin-Resource-Policy", "same-origin");
    }
  };
  s.server.Get(".*", [&s, common](const httplib::Request& req, httplib::Response& res) {
    common(res);
    // httplib cuts every answer, errors too, by the ranges it parsed from the request with rules
    // of its own (it would send overlapping ones, each in full, and a 404's body cut to a
    // range): they are cleared, and only a range of ours is put back, on a 206. The request is
    // httplib's own object, not const.
    auto& honoured = const_cast<httplib::Request&>(req).ranges;
    honoured.clear();
    // httplib 0.11 bounds each header line (8 KiB) but not their number; a request with more
    // than a browser ever sends is refused here, after parsing.
    if (req.headers.size() > kMaxHeaders) {
      res.status = 431;
      res.set_header("Connection", "close");
      return;
    }
    const std::optional<std::filesystem::path> rel = request_relative_path(req.path);
    struct stat st {};  // of the file opened (open_beneath's fstat)
    int fd = rel ? open_beneath(s.root_fd, s.root, *rel, req.path, st) : -1;
    if (fd < 0 && rel && s.fallback_fd >= 0) fd = open_beneath(s.fallback_fd, s.fallback, *rel, req.path, st);
    if (fd < 0) {
      res.status = 404;
      res.set_content("not found\n", "text/plain");
      return;
    }
    auto file = std::make_shared<OpenFile>(fd);  // closed on every path from here
    const auto size = static_cast<std::uint64_t>(st.st_size);
    const std::string etag = fmt::format("\"{:x}-{:x}\"", size,
                                         static_cast<std::uint64_t>(st.st_mtim.tv_sec) * 1000000000ull +
                                             static_cast<std::uint64_t>(st.st_mtim.tv_nsec));
    res.set_header("ETag", etag);
    res.set_header("Last-Modified", http_date(st.st_mtim.tv_sec));
    res.set_header("Accept-Ranges", "bytes");
    // Every file revalidated (a 304 when unchanged): `package -y` writes a package again under
    // the same names, and a cache must not pair a new manifest with old segments.
    res.set_header("Cache-Control", "no-cache");
    if (req.get_header_value("If-None-Match") == etag) {
      res.status = 304;
      return;
    }
    if (req.has_header("Range")) {
      const auto ranges = parse_byte_ranges(req.get_header_value("Range"), size);
      if (!ranges) {
        res.status = 416;
        res.set_header("Content-Range", fmt::format("bytes */{}", size));
        return;
      }
      // One range only: httplib 0.11's multipart answers from a content provider give each
      // part's Content-Range a total of 0, and a player asks for one range at a time.
      if (ranges->size() == 1)
        honoured.emplace_back(static_cast<ssize_t>(ranges->front().first),
                              static_cast<ssize_t>(ranges->front().last));
    }
    const std::string type(media_type(*rel));
    if (size == 0) {  // httplib 0.11 would wait forever on a provider of nothing
      res.set_content("", type);
      return;
    }
    // The file read from disk (the page cache) into a buffer of the thread's, in pieces of
    // 256 KiB (a segment in one or two writes); httplib cuts the ranges out of it. Not mapped:
    // unmapping a file per answer in a process of many threads costs a TLB shootdown on every
    // core, and halved the rate under load.
    res.set_content_provider(
        static_cast<std::size_t>(size), type,
        [file](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
          thread_local std::vector<char> buf(std::size_t{256} << 10);
          while (length > 0) {
            const ssize_t n =
                ::pread(file->fd, buf.data(), std::min(length, buf.size()), static_cast<off_t>(offset));
            if (n <= 0) return false;
            if (!sink.write(buf.data(), static_cast<std::size_t>(n))) return false;
            offset += static_cast<std::size_t>(n);
            length -= static_cast<std::size_t>(n);
          }
          return true;
        },
        [file](bool) mutable { file.reset(); });
  });
  s.server.Options(".*", [&s, common](const httplib::Request&, httplib::Response& res) {
    common(res);
    if (s.options.cors) {
      res.set_header("Access-Control-Allow-Methods", "GET, HEAD, OPTIONS");
      res.set_header("Access-Control-Allow-Headers", "Range, If-None-Match");
    }
    res.status = 204;
  });
}

PackageServer::~PackageServer() {
  stop();
  if (impl_->root_fd >= 0) ::close(impl_->root_fd);
  if (impl_->fallback_fd >= 0) ::close(impl_->fallback_fd);
}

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
  Impl& s = *impl_;
  bind();
  s.running = true;
  // A stop asked for before this point ends the run here; one asked for after it waits in
  // `stop` until httplib is listening (its stop does nothing before), then stops it.
  if (!s.stop_requested && !s.server.listen_after_bind() && !s.stop_requested) {
    s.running = false;
    throw IoError(fmt::format("{}:{}: the server could not run", s.options.host, s.port));
  }
  s.running = false;
}

void PackageServer::stop() {
  if (!impl_) return;
  Impl& s = *impl_;
  s.stop_requested = true;
  while (s.running && !s.server.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  s.server.stop();
}

}  // namespace tempomesh
