// Files in and out, safely: inputs must be regular files of a bounded size;
// outputs are written under a temporary name in their destination folder and
// renamed into place only when the work succeeded, so that a failed or
// interrupted run never loses or truncates a file that existed before it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace tempomesh {
namespace detail {
struct CleanupEntry;  // a path the signal clean-up removes (files.cpp)
}

/// Default upper bound of an input file read whole (bytes): 4 GiB.
inline constexpr std::uint64_t kMaxInputFileBytes = std::uint64_t{4} << 30;

/// Throws IoError naming `path` unless it is a regular file (symbolic links
/// followed): "no such file", "is a folder", "is not a regular file (a device,
/// FIFO or socket)".
void check_regular_file(const std::filesystem::path& path);

/// The whole regular file `path`, at most `max_bytes` long. Opens without
/// blocking (a FIFO is refused, never waited on), checks the opened file is
/// regular and no larger than `max_bytes`, and reads it. Throws IoError naming
/// the path and the problem.
std::string read_regular_file(const std::filesystem::path& path,
                              std::uint64_t max_bytes = kMaxInputFileBytes);

/// One output file under construction. The constructor creates a new, empty
/// temporary file beside `path` (".NAME.tmp-XXXXXXXX" in the same folder, so
/// the final rename is atomic); write it through `temp()`, then `commit()`
/// renames it onto `path`. A StagedFile destroyed before `commit()` removes its
/// temporary, and so does the signal clean-up (`install_signal_cleanup`): an
/// existing file at `path` is replaced only by a complete new one, never
/// truncated or removed.
class StagedFile {
 public:
  explicit StagedFile(std::filesystem::path path);
  StagedFile(StagedFile&& other) noexcept;
  StagedFile& operator=(StagedFile&& other) noexcept;
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile();

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] const std::filesystem::path& temp() const { return temp_; }
  [[nodiscard]] bool committed() const { return committed_; }
  /// Renames the temporary onto `path()`. Throws IoError naming the path.
  void commit();
  /// Removes the temporary (also done by the destructor when not committed).
  void discard() noexcept;

 private:
  std::filesystem::path path_, temp_;
  detail::CleanupEntry* entry_ = nullptr;
  bool committed_ = false;
};

/// Writes `data` to `path` through a StagedFile: all of it or nothing.
void write_file_atomically(const std::filesystem::path& path, std::string_view data);

/// The outputs of one run, committed together: files are staged beside their
/// destinations and renamed into place only by `commit()`. Until then nothing
/// that existed is touched; destroying an uncommitted set removes its
/// temporaries and the folders it created (when they are empty).
class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();

  /// Makes sure `folder` exists, creating it (and missing parents) when needed;
  /// the folders it created are removed again if the set is not committed.
  void make_folder(const std::filesystem::path& folder);
  /// Stages `data` for `path`. Throws IoError when `path` is already in the set.
  void write(const std::filesystem::path& path, std::string_view data);
  /// A staged file to write by other means (a stream); committed with the rest.
  StagedFile& stage(const std::filesystem::path& path);
  /// Renames every staged file into place, in the order staged. Returns their paths.
  std::vector<std::filesystem::path> commit();

  [[nodiscard]] std::size_t size() const { return files_.size(); }

 private:
  struct Folder {
    std::filesystem::path path;
    detail::CleanupEntry* entry = nullptr;
  };
  std::vector<std::unique_ptr<StagedFile>> files_;
  std::vector<Folder> folders_;  // the folders this set created, outermost first
  bool committed_ = false;
};

/// For a program (the CLI), not a library: on SIGINT, SIGTERM or SIGHUP
/// removes every uncommitted StagedFile's temporary and every folder an
/// OutputSet created, prints one line on stderr and exits with 128 + the signal
/// (130, 143, 129). SIGXFSZ (the file-size limit) is ignored, so that a write
/// past the limit fails with EFBIG and takes the ordinary error path. Temporaries
/// are only registered for this clean-up once it is installed.
void install_signal_cleanup();

/// Whether `a` and `b` name the same file (hard links and symbolic links
/// resolved); false when either does not exist.
bool same_file(const std::filesystem::path& a, const std::filesystem::path& b);

}  // namespace tempomesh
