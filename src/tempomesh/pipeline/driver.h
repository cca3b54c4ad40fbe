// The encoder's side of the pipeline, written once: a run reads a sequence (the frames its
// selection chose), derives from the source the defaults every output codes with, tracks the
// frames once (remesh a key, deform it onto the others), loads each frame's own texture, and
// hands every finished key-frame group, in order, to its sinks. What differs between
// `encode`, `package` and `track` is where the groups go: the stream writer
// (pipeline/encode.h), one sink per rendition (pipeline/package.h), the tracked frames' files
// (pipeline/track_files.h). A new output is a sink.
#pragma once

#include "tempomesh/audio/sound.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/image.h"
#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/options.h"
#include "tempomesh/track/track.h"

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// What a run derived from its source before the first frame: the defaults that every sink
/// codes with. For frames chosen from a longer input (`Sequence::selected`), the reference is
/// the input's first frame, as for every other chunk of it, so that chunks made apart agree
/// and join (codec/concat.h, package/package_concat.h).
struct RunSetup {
  std::size_t frames = 0;          ///< Of the run.
  double diagonal = 0.0;           ///< The reference frame's bounding-box diagonal.
  std::string units;               ///< Guessed from the diagonal (`guess_units`); empty when unknown.
  double fps = 0.0;                ///< The option's, else the sequence's, else 30.
  std::optional<ChunkInfo> chunk;  ///< Where the frames lie in a longer input (`chunk_info`).
  /// The reference frame's texture size (0 without a texture track).
  int texture_width = 0, texture_height = 0;
  /// The sound track's sound at kSoundRate (null without one), and the sample of it where the
  /// input's frame 0 starts (`SoundTrackOptions::offset`).
  std::shared_ptr<const Sound> sound;
  std::int64_t sound_start = 0;
};

/// One input frame of a group, as the driver read it.
struct GroupInput {
  std::string name;                      ///< Its file (`Sequence::frame_name`).
  std::size_t input_frame = 0;           ///< Its index in the input (`Sequence::source_frame`).
  double read_seconds = 0.0;             ///< Reading it (and, for the first, the run's set-up).
  std::shared_ptr<const Image> texture;  ///< Its own texture (with a texture track; else null).
};

/// A key-frame group as the tracker hands it over: its frames in order, the key first.
struct TrackedGroup {
  std::vector<TrackedFrame> frames;
  std::vector<GroupInput> inputs;  ///< Per frame.
  /// The index in `frames` of the remeshed frame, whose own texture is the group's atlas.
  std::size_t remeshed = 0;
  /// The group's time span of the sound track, coded (with a sound track).
  std::optional<SegmentSound> sound;
};

/// Where a run's groups go.
class GroupSink {
 public:
  virtual ~GroupSink() = default;
  /// Before the first group, with the run's defaults.
  virtual void begin(const RunSetup& setup) = 0;
  /// Each group, in order. A MeshError is reported naming the group's frames.
  virtual void write(const TrackedGroup& group) = 0;
  /// After the last group.
  virtual void finish() = 0;
};

/// Progress of a run.
struct RunCallbacks {
  /// After each frame is read and given to the tracker, with the frames so far (a bar's count).
  std::function<void(std::size_t)> on_frame;
};

/// What a run did.
struct RunReport {
  RunSetup setup;
  std::size_t groups = 0, key_frames = 0;
  double seconds = 0.0;
};

/// Reads `sequence`, tracks it with `options.track` and hands every group to each sink in
/// turn (with `options.texture.enabled`, each frame's own texture with it). Throws Error
/// naming the frame (a frame that cannot be read or tracked, one without a texture for the
/// texture track) or the group (a sink's MeshError); the options are checked first
/// (`check_options`).
RunReport run_pipeline(const Sequence& sequence, const PipelineOptions& options,
                       const std::vector<GroupSink*>& sinks, const RunCallbacks& callbacks = {});

/// The chunk record of a run over `sequence`: none for a whole input, else where the chosen
/// frames lie in it. Throws Error when the input has more frames than a stream can count.
std::optional<ChunkInfo> chunk_info(const Sequence& sequence);

/// Where input frame `input_frame` starts in the sound track, samples at kSoundRate from the
/// input's frame 0, for frames at `input_fps`: round(input_frame x kSoundRate / input_fps).
std::uint64_t frame_sample(std::uint64_t input_frame, double input_fps);

/// The stream writer's options for a stream coded with `options` in a run set up as `setup`:
/// its tolerance, UV bits, rate, units, chunk record, the texture track's codec and atlas size
/// (with `options.texture.enabled`), and the sound track's channels (with a sound).
StreamWriterOptions stream_options(const PipelineOptions& options, const RunSetup& setup);

}  // namespace tempomesh
