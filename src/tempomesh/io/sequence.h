// A sequence of mesh frames, loaded one frame at a time.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/io/gltf.h"
#include "tempomesh/io/io.h"

#include <cstddef>
#include <deque>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tempomesh {

/// Options for `Sequence::open`.
struct SequenceOptions {
  ReadOptions read;           ///< How each frame file is read.
  GltfAnimationOptions gltf;  ///< Clip and fps when the input is one animated glTF file.
  /// The frames' textures when the meshes don't name them (or to replace what
  /// they name): a folder (every .png/.jpg/.jpeg in it, sorted numerically) or
  /// a printf pattern (`tex/%05d.png`); one image per frame, in frame order.
  /// Empty: each frame's own (OBJ `map_Kd`, PLY `TextureFile`, glTF image URI).
  std::string textures;
};

/// Which frames of a sequence a run uses: frames `first` to `last` (inclusive,
/// counted from 0 in the sequence's order; a `last` past the end means to the
/// end), every `every`-th of them from `first` on.
struct FrameRange {
  std::size_t first = 0;
  std::size_t last = std::numeric_limits<std::size_t>::max();
  std::size_t every = 1;  ///< 1: every frame; 2: first, first + 2, ...

  /// Parses "A-B", "A-" (to the end) or "A" (one frame); `every` stays 1.
  /// Throws Error naming `option` and the text when it is not such a range or
  /// it is empty (B < A).
  static FrameRange parse(std::string_view text, std::string_view option = "--frames");
  /// Whether the range keeps every frame of any sequence.
  [[nodiscard]] bool all() const {
    return first == 0 && every == 1 && last == std::numeric_limits<std::size_t>::max();
  }
};

/// Frames of a 4D capture. Frames are read on demand by `load`, so memory does
/// not grow with the length of the sequence.
class Sequence {
 public:
  /// Opens one of:
  /// - a folder: every mesh file in it (by extension), sorted numerically
  ///   (`2.obj` before `10.obj`);
  /// - a printf pattern such as `frames/%05d.obj` or `mesh_%d.ply`: the files
  ///   of that folder that match, sorted by their number;
  /// - a `.gltf`/`.glb` file with animations: the clip baked at `options.gltf.fps`;
  /// - any other mesh file: a sequence of one frame.
  /// Throws IoError when nothing matches or the input does not exist, and
  /// when `options.textures` lists no image or not one per frame.
  static Sequence open(const std::string& spec, const SequenceOptions& options = {});

  /// A sequence of the given files, in the given order.
  static Sequence from_files(std::vector<std::filesystem::path> files, const SequenceOptions& options = {});

  /// The frames of `range` as a sequence of their own (frame `i` of the result
  /// is frame `source_frame(i)` of this one; its textures and what `reads`
  /// refuses stay this sequence's; its fps is this one's / `range.every`). Throws IoError naming the sequence
  /// when the range holds none of its frames.
  [[nodiscard]] Sequence select(const FrameRange& range) const;
  /// Which frame of the sequence `open`/`from_files` made frame `i` is (`i`
  /// unless `select` chose frames).
  [[nodiscard]] std::size_t source_frame(std::size_t i) const;
  /// Whether `select` chose frames (some of the source's are left out).
  [[nodiscard]] bool selected() const { return !chosen_.empty(); }
  /// Frames of the source sequence before any `select`.
  [[nodiscard]] std::size_t source_size() const;
  /// Source frames from one chosen frame to the next (the product of the `every`s of `select`; 1 without).
  [[nodiscard]] std::size_t source_step() const { return step_; }
  /// Reads frame `i` of the source sequence (before any `select`), as `load` would.
  [[nodiscard]] Mesh load_source(std::size_t i) const;

  [[nodiscard]] std::size_t size() const;
  /// File name of frame `i` (for a baked glTF clip: `file.glb#clip@frame`).
  [[nodiscard]] std::string frame_name(std::size_t i) const;
  /// Reads frame `i` (with `textures()[i]` as its texture path when textures were
  /// named). Throws IoError naming the frame's file on bad input.
  [[nodiscard]] Mesh load(std::size_t i) const;
  /// What the sequence was opened from ("folder", "pattern", "gltf clip", "file", "files").
  [[nodiscard]] const std::string& kind() const { return kind_; }
  /// The name to give the sequence in a message: what `open` was given, or
  /// for a list of files the file (one) or "N files".
  [[nodiscard]] const std::string& source() const { return source_; }
  /// Frames per second when the source knows it (a glTF clip), else 0.
  [[nodiscard]] double fps() const { return fps_; }
  /// Every animation clip of the glTF file the sequence bakes (empty otherwise).
  [[nodiscard]] std::vector<GltfClip> clips() const;
  /// The files the sequence reads: its frame files, or the one glTF file.
  [[nodiscard]] const std::vector<std::filesystem::path>& files() const { return files_; }
  /// Whether writing `path` would destroy or join this sequence: it is one of
  /// the sequence's files (links resolved), or it lies in the folder a folder
  /// or pattern sequence was listed from and would be listed there (a mesh
  /// file; a name the pattern matches). Commands refuse such outputs.
  [[nodiscard]] bool reads(const std::filesystem::path& path) const;
  /// The folder a folder or pattern sequence lists (empty for other kinds).
  [[nodiscard]] const std::filesystem::path& folder() const { return folder_; }
  /// The images `SequenceOptions::textures` named, one per frame (empty without it).
  [[nodiscard]] const std::vector<std::filesystem::path>& textures() const { return textures_; }

 private:
  std::string kind_, source_;
  double fps_ = 0.0;
  SequenceOptions options_;
  std::vector<std::filesystem::path> files_;
  std::filesystem::path folder_;
  std::string pattern_;                        // the file-name pattern of a pattern sequence
  std::shared_ptr<const GltfAnimation> gltf_;  // shared so Sequence stays copyable
  std::string gltf_name_;
  std::vector<std::filesystem::path> textures_;
  std::vector<std::size_t> chosen_;  // select's frames of the source (empty: all of them)
  std::size_t step_ = 1;             // source frames between chosen ones

  void attach_textures();
};

/// Reads a sequence's frames in order, the next few read ahead on the thread pool
/// (core/parallel.h) while the caller works on the current one: the reading of
/// a key-frame group then takes all the cores, not one. Memory: at most `ahead`
/// frames beyond the one returned. Results do not depend on the thread count.
class FrameReader {
 public:
  /// The default read-ahead: one frame per thread the pool runs, at most this many.
  static constexpr std::size_t kMaxDefaultAhead = 4;
  /// Reads `sequence` (which must outlive the reader), `ahead` frames ahead
  /// (default: one per thread, at most kMaxDefaultAhead; 0: none, each frame
  /// read when asked for).
  explicit FrameReader(const Sequence& sequence, std::optional<std::size_t> ahead = std::nullopt);
  FrameReader(const FrameReader&) = delete;
  FrameReader& operator=(const FrameReader&) = delete;
  ~FrameReader();  ///< Waits for the frames being read, and reads those queued (up to `ahead`).

  /// The next frame (0, 1, ...: `frames_read()` before the call), or null after
  /// the last; `seconds` gets the time its reading took. Throws what
  /// Sequence::load throws for it (the next call then gives the frame after it).
  std::shared_ptr<const Mesh> next(double* seconds = nullptr);
  [[nodiscard]] std::size_t frames_read() const { return next_; }

 private:
  struct Pending;
  const Sequence& sequence_;
  std::size_t ahead_ = 0, next_ = 0, started_ = 0;
  std::deque<std::shared_ptr<Pending>> pending_;  // frames next_ .. started_ - 1
};

/// Orders strings by their digit runs' numeric values: "2.obj" < "10.obj".
bool natural_less(const std::string& a, const std::string& b);

}  // namespace tempomesh
