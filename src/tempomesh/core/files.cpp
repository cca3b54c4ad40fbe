#include "tempomesh/core/files.h"

#include "tempomesh/core/error.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <random>
#include <utility>

namespace tempomesh {
namespace detail {

/// A temporary file or a folder made for an output, in a list the signal
/// handler walks. Entries are published once (path never changes after) and
/// never freed, so the handler only reads immutable memory and an atomic flag.
struct CleanupEntry {
  std::atomic<bool> live{true};
  bool folder = false;
  char* path = nullptr;  // NUL-terminated, owned, immutable
  CleanupEntry* next = nullptr;
};

}  // namespace detail

namespace {

using detail::CleanupEntry;

std::atomic<bool> g_cleanup_installed{false};
std::atomic<CleanupEntry*> g_cleanup_head{nullptr};

/// Registers `path` for the signal clean-up (nullptr when it is not installed).
CleanupEntry* register_cleanup(const std::filesystem::path& path, bool folder) {
  if (!g_cleanup_installed.load(std::memory_order_acquire)) return nullptr;
  auto* e = new CleanupEntry;  // NOLINT(cppcoreguidelines-owning-memory): kept for the process
  e->folder = folder;
  const std::string& s = path.native();
  e->path = new char[s.size() + 1];  // NOLINT(cppcoreguidelines-owning-memory)
  std::memcpy(e->path, s.c_str(), s.size() + 1);
  CleanupEntry* head = g_cleanup_head.load(std::memory_order_relaxed);
  do {
    e->next = head;
  } while (
      !g_cleanup_head.compare_exchange_weak(head, e, std::memory_order_release, std::memory_order_relaxed));
  return e;
}

void release_cleanup(CleanupEntry* e) {
  if (e) e->live.store(false, std::memory_order_release);
}

void write_stderr(const char* s) {
  const std::size_t n = std::strlen(s);
  if (::write(STDERR_FILENO, s, n) < 0) {
    // nothing to do: the process is exiting
  }
}

extern "C" void cleanup_and_exit(int sig) {
  // Async-signal-safe only: atomic loads, unlink, rmdir, write, _exit.
  bool removed = false;
  for (int pass = 0; pass < 2; ++pass) {  // files, then the (newest first) folders
    for (CleanupEntry* e = g_cleanup_head.load(std::memory_order_acquire); e; e = e->next) {
      if (!e->live.load(std::memory_order_acquire) || e->folder != (pass == 1)) continue;
      removed |= (e->folder ? ::rmdir(e->path) : ::unlink(e->path)) == 0;
    }
  }
  write_stderr(sig == SIGINT    ? "\ntempomesh: interrupted"
               : sig == SIGTERM ? "\ntempomesh: terminated"
                                : "\ntempomesh: hung up");
  write_stderr(removed ? "; unfinished outputs removed\n" : "\n");
  ::_exit(128 + sig);
}

std::string random_suffix() {
  thread_local std::mt19937_64 rng([] {
    std::random_device rd;
    return (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^ static_cast<std::uint64_t>(::getpid());
  }());
  return fmt::format("{:08x}", static_cast<std::uint32_t>(rng()));
}

std::string describe_file_type(mode_t mode) {
  if (S_ISDIR(mode)) return "is a folder, not a file";
  if (S_ISFIFO(mode)) return "is a FIFO, not a regular file";
  if (S_ISSOCK(mode)) return "is a socket, not a regular file";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "is a device, not a regular file";
  return "is not a regular file";
}

}  // namespace

void check_regular_file(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) throw IoError(fmt::format("{}: no such file", path.string()));
    throw IoError(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  }
  if (!S_ISREG(st.st_mode))
    throw IoError(fmt::format("{}: {}", path.string(), describe_file_type(st.st_mode)));
}

std::string read_regular_file(const std::filesystem::path& path, std::uint64_t max_bytes) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; the mode is checked next.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) throw IoError(fmt::format("{}: no such file", path.string()));
    throw IoError(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw IoError(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  if (!S_ISREG(st.st_mode))
    throw IoError(fmt::format("{}: {}", path.string(), describe_file_type(st.st_mode)));
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes)
    throw IoError(
        fmt::format("{}: {} bytes, more than the {} this reader accepts", path.string(), size, max_bytes));
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  std::string data;
  data.resize(static_cast<std::size_t>(size));
  std::size_t have = 0;
  while (have < data.size()) {
    const ssize_t n = ::read(fd, data.data() + have, data.size() - have);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw IoError(fmt::format("{}: read error: {}", path.string(), std::strerror(errno)));
    if (n == 0) break;  // shrank while reading: keep what is there
    have += static_cast<std::size_t>(n);
  }
  data.resize(have);
  return data;
}

namespace {

/// Writes `data` into the staged file's temporary; errors name the destination.
void write_all(const StagedFile& staged, std::string_view data) {
  const std::string shown = staged.path().string();
  const int fd = ::open(staged.temp().c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) throw IoError(fmt::format("{}: cannot write: {}", shown, std::strerror(errno)));
  std::size_t done = 0;
  int err = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      err = errno;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) throw IoError(fmt::format("{}: write failed: {}", shown, std::strerror(err)));
}

}  // namespace

// --- StagedFile ---

StagedFile::StagedFile(std::filesystem::path path) : path_(std::move(path)) {
  const std::filesystem::path folder = path_.has_parent_path() ? path_.parent_path() : ".";
  const std::string name = path_.filename().string();
  if (name.empty() || name == "." || name == "..")
    throw IoError(fmt::format("{}: not a file name", path_.string()));
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::filesystem::path temp = folder / fmt::format(".{}.tmp-{}", name, random_suffix());
    // Registered before it exists, so a signal at any moment finds it.
    CleanupEntry* entry = register_cleanup(temp, false);
    const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      temp_ = std::move(temp);
      entry_ = entry;
      return;
    }
    const int err = errno;
    release_cleanup(entry);
    if (err != EEXIST)
      throw IoError(fmt::format("{}: cannot create: {}", path_.string(), std::strerror(err)));
  }
  throw IoError(fmt::format("{}: cannot create a temporary file beside it", path_.string()));
}

StagedFile::StagedFile(StagedFile&& other) noexcept
    : path_(std::move(other.path_)),
      temp_(std::move(other.temp_)),
      entry_(std::exchange(other.entry_, nullptr)),
      committed_(std::exchange(other.committed_, true)) {}

StagedFile& StagedFile::operator=(StagedFile&& other) noexcept {
  if (this != &other) {
    discard();
    path_ = std::move(other.path_);
    temp_ = std::move(other.temp_);
    entry_ = std::exchange(other.entry_, nullptr);
    committed_ = std::exchange(other.committed_, true);
  }
  return *this;
}

StagedFile::~StagedFile() { discard(); }

void StagedFile::discard() noexcept {
  if (committed_ || temp_.empty()) return;
  ::unlink(temp_.c_str());
  release_cleanup(entry_);
  entry_ = nullptr;
  committed_ = true;  // nothing left to do
}

void StagedFile::commit() {
  if (committed_) throw IoError(fmt::format("{}: already committed or discarded", path_.string()));
  if (::rename(temp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    discard();
    throw IoError(fmt::format("{}: cannot move into place: {}", path_.string(), std::strerror(err)));
  }
  release_cleanup(entry_);
  entry_ = nullptr;
  committed_ = true;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view data) {
  StagedFile staged(path);
  write_all(staged, data);
  staged.commit();
}

// --- OutputSet ---

OutputSet::~OutputSet() {
  if (committed_) return;
  files_.clear();  // removes the temporaries
  for (auto it = folders_.rbegin(); it != folders_.rend(); ++it) {
    std::error_code ec;
    std::filesystem::remove(it->path, ec);  // only if empty: never what others put there
    release_cleanup(it->entry);
  }
}

void OutputSet::make_folder(const std::filesystem::path& folder) {
  std::error_code ec;
  if (std::filesystem::is_directory(folder, ec)) return;
  if (std::filesystem::exists(folder, ec))
    throw IoError(fmt::format("{}: exists and is not a folder", folder.string()));
  // Create each missing level, remembering which ones this run made.
  std::vector<std::filesystem::path> missing;
  for (std::filesystem::path p = folder; !p.empty() && !std::filesystem::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    CleanupEntry* entry = register_cleanup(*it, true);
    if (::mkdir(it->c_str(), 0777) != 0) {
      const int err = errno;
      release_cleanup(entry);
      if (err == EEXIST) continue;  // made meanwhile by someone else: not ours to remove
      throw IoError(fmt::format("{}: cannot create the folder: {}", it->string(), std::strerror(err)));
    }
    folders_.push_back(Folder{*it, entry});
  }
}

void OutputSet::write(const std::filesystem::path& path, std::string_view data) {
  StagedFile& staged = stage(path);
  write_all(staged, data);
}

StagedFile& OutputSet::stage(const std::filesystem::path& path) {
  if (committed_) throw IoError(fmt::format("{}: the outputs were already committed", path.string()));
  for (const auto& f : files_)
    if (f->path() == path) throw IoError(fmt::format("{}: written twice by one run", path.string()));
  files_.push_back(std::make_unique<StagedFile>(path));
  return *files_.back();
}

std::vector<std::filesystem::path> OutputSet::commit() {
  std::vector<std::filesystem::path> paths;
  paths.reserve(files_.size());
  for (auto& f : files_) {
    if (!f->committed()) f->commit();
    paths.push_back(f->path());
  }
  for (auto& folder : folders_) release_cleanup(folder.entry);
  committed_ = true;
  return paths;
}

void install_signal_cleanup() {
  g_cleanup_installed.store(true, std::memory_order_release);
  struct sigaction sa {};
  sa.sa_handler = cleanup_and_exit;
  sigemptyset(&sa.sa_mask);
  sigaddset(&sa.sa_mask, SIGINT);
  sigaddset(&sa.sa_mask, SIGTERM);
  sigaddset(&sa.sa_mask, SIGHUP);
  sa.sa_flags = 0;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
  std::signal(SIGXFSZ, SIG_IGN);
}

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

}  // namespace tempomesh
