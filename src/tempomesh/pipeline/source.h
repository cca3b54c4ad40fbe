// The read side of the pipeline, written once: one source of decoded frames that opens a
// .tmv stream, a package's folder, its manifest or its URL, and hands the frames of a range
// with their pictures (the texture track decoded in step with the geometry) to a writer
// (io/frame_writer.h: OBJ/PLY frames, glTF binaries), group by group. `decode`, `export`,
// `info` and `eval` read through it.
#pragma once

#include "tempomesh/audio/sound.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/eval/sequence_eval.h"
#include "tempomesh/io/frame_writer.h"
#include "tempomesh/package/manifest.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `FrameSource`.
struct SourceOptions {
  std::size_t rendition = 0;  ///< Of a package: which rendition (0: the finest).
  bool pictures = true;       ///< Decode the texture track's pictures (when there is one).
  /// Leave out a damaged group (reported) instead of failing: a stream's segment whose
  /// checksum or decoding fails, a package's group whose file's size or SHA-256 is not the
  /// manifest's.
  bool skip_damaged = false;
  /// Hand over only every N-th frame of a range, from its first (the others are still
  /// decoded: a frame needs its group's frames before it).
  std::size_t every = 1;
  int subdivide = 0;  ///< Levels of butterfly subdivision (core/subdivide.h) of each frame handed over.
  /// Decode the sound track of the range read (`SourceRead::sound`), when there is one.
  bool sound = true;
};

/// What a source holds.
struct SourceInfo {
  std::string name;  ///< As opened.
  bool package = false, remote = false;
  std::size_t frames = 0;
  double fps = 0.0;
  std::string units;       ///< "mm", ... or empty.
  double tolerance = 0.0;  ///< The stream's (a package's rendition's).
  bool texture = false;    ///< A texture track (the package's rendition's).
  std::uint32_t texture_codec = 0;
  int texture_width = 0, texture_height = 0;
  SoundTrackInfo sound;            ///< The sound track (codec 0: none).
  std::vector<FrameGroup> groups;  ///< Key-frame groups (a package's tolerance and units per rendition).
  std::size_t renditions = 1;
  std::string rendition;  ///< Of a package: the id of the rendition read.
  /// Where the key frames' texture names resolve: the stream's folder, the package's (empty
  /// over HTTP).
  std::filesystem::path folder;
};

/// A group left out (`SourceOptions::skip_damaged`).
struct DamagedGroup {
  std::size_t first_frame = 0, frames = 0;
  std::string error;
};

/// What `FrameSource::read` did.
struct SourceRead {
  std::size_t decoded = 0;  ///< Frames decoded in the range (those `every` leaves out too).
  std::size_t written = 0;  ///< Frames handed to the writer.
  std::vector<DamagedGroup> damaged;
  /// With a sound track (and `SourceOptions::sound`): the range's sound, from the start of its
  /// first frame to the end of its last, at kSoundRate and normal speed whatever `every` is;
  /// silence where a group was left out (`damaged`) or its sound was (`sound_damaged`).
  Sound sound;
  std::vector<DamagedGroup> sound_damaged;
  double decode_seconds = 0.0, texture_seconds = 0.0, write_seconds = 0.0;
};

/// The sound of a range alone (`FrameSource::sound`).
struct SourceSound {
  Sound sound;  ///< As `SourceRead::sound`: the range's time span, silence where a group's was lost.
  std::vector<DamagedGroup> damaged;
};

/// A texture file that a stream's key frames name (a stream without a texture track).
struct KeyTexture {
  std::string reference;       ///< As the stream holds it.
  std::filesystem::path path;  ///< Where a decoder looks for it.
  bool found = false;
  std::size_t first_frame = 0, frames = 0;  ///< The first group that names it.
};

/// One frame decoded alone (`FrameSource::frame_at`).
struct DecodedFrame {
  Mesh mesh;
  Image picture;  ///< From the texture track (empty without one).
};

/// Decoded frames from a stream or a package.
class FrameSource {
 public:
  /// Opens `input`: a `.tmv`, or a package (its folder, its manifest, or `http://.../manifest.json`;
  /// `is_package`). Throws Error (no such rendition), IoError or DecodeError naming it.
  static FrameSource open(const std::string& input, const SourceOptions& options = {});
  ~FrameSource();
  FrameSource(FrameSource&&) noexcept;
  FrameSource& operator=(FrameSource&&) noexcept;

  [[nodiscard]] const SourceInfo& info() const;
  /// Reads rendition `rendition` of a package from here on (a player's switch, at a group);
  /// throws Error when there is none (a stream has one).
  void set_rendition(std::size_t rendition);
  /// A stream's reader (null for a package): its header, segments and index as they are.
  [[nodiscard]] const StreamReader* stream() const;
  /// A package's manifest (null for a stream).
  [[nodiscard]] const PackageManifest* manifest() const;
  /// Every byte read so far from a package (a stream's file size).
  [[nodiscard]] std::uint64_t bytes_read() const;
  /// The texture files the key frames of the groups holding frames [first, last] name, each
  /// once, in order (a stream without a texture track; a package's are not fetched to list
  /// them: none). A damaged group is left to `read`.
  [[nodiscard]] std::vector<KeyTexture> key_textures(
      std::size_t first = 0, std::size_t last = std::numeric_limits<std::size_t>::max()) const;

  /// Decodes the groups that hold frames [first, last] and hands their frames in the range
  /// (every `every`-th) to `writer`, each group announced first (`begin_group`, once it has a
  /// frame to hand over); then calls `writer.finish()`. `on_frame(frame, n)` after each frame
  /// handed over (n so far), `on_damage` for a group left out. Throws DecodeError naming the group on
  /// damage (unless `skip_damaged`).
  /// Frame `frame` alone, with its picture: its group decoded up to it.
  DecodedFrame frame_at(std::size_t frame);

  /// The sound of frames [first, last] (as `read` gives it), the frames not decoded; none
  /// without a sound track. A damaged group's sound is silence with `skip_damaged` (reported
  /// to `on_damage`), else a DecodeError.
  SourceSound sound(std::size_t first, std::size_t last,
                    const std::function<void(const DamagedGroup&)>& on_damage = {});
  /// The groups that hold frames of [first, last], in order (pointers into `info().groups`).
  [[nodiscard]] std::vector<const FrameGroup*> groups(std::size_t first, std::size_t last) const;
  /// Group `group`'s texture block (its packets as coded): a stream's segment's, a package's
  /// rendition's file. Throws Error without a texture track, DecodeError on damage.
  SegmentTexture texture_block(std::size_t group);

  SourceRead read(std::size_t first, std::size_t last, FrameWriter& writer,
                  const std::function<void(std::size_t, std::size_t)>& on_frame = {},
                  const std::function<void(const DamagedGroup&)>& on_damage = {});

 private:
  FrameSource();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whether `input` names a package (an `http://` URL, a `manifest.json`, or a folder holding
/// one) rather than a stream.
bool is_package(const std::string& input);

/// `evaluate_sequence` with the frames under test decoded from `test` (its frames
/// [first, first + reference.size()), paired with the reference's in order; each frame's
/// picture from the texture track is its texture).
SequenceEvaluation evaluate_source(const Sequence& reference, FrameSource& test, std::size_t first,
                                   const Sequence* ground_truth = nullptr, const CompareOptions& options = {},
                                   const FrameEvaluationSink& on_frame = {});

}  // namespace tempomesh
