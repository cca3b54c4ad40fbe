// What `encode`, `package` and `track` share, in one type: how a sequence is tracked and
// coded (`PipelineOptions`), each option with one name, one default and one range check
// (`check_options`). A package's ladder is a list of per-rendition overrides of it
// (`Rendition`, `rendition_options`).
#pragma once

#include "tempomesh/texture/bake.h"
#include "tempomesh/track/track.h"
#include "tempomesh/video/video.h"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace tempomesh {

/// The default tolerance as a share of the reference frame's bounding-box diagonal (D1 PSNR
/// >= 70 dB against the input on the data in docs/BENCHMARKS.md).
inline constexpr double kDefaultToleranceShare = 2.5e-4;
/// Tolerance shares a run takes: (0, kMaxToleranceShare).
inline constexpr double kMaxToleranceShare = 0.1;
/// A decoded vertex farther than this many tolerances from its input frame's surface lags: the
/// coding keeps every vertex within one tolerance of the tracked one, so the rest is tracking
/// that did not follow (a limb, a crevice) or a key's remesh that left detail out. Four: on the
/// sample, 2 mm at its 0.49 mm tolerance.
inline constexpr double kLagTolerances = 4.0;
/// Largest default atlas side (a bigger input texture is scaled down to it).
inline constexpr int kDefaultMaxTextureSide = 2048;
/// UV quantization bits a run takes (the stream writer's range).
inline constexpr int kMinUvBits = 1, kMaxUvBits = 20;

/// The texture track (docs/FORMAT.md, "Texture track"): every frame's own texture re-baked
/// onto its key frame's atlas and coded as video, one closed group of pictures per group.
struct TextureTrackOptions {
  /// Re-bake every frame's texture (every frame needs one: `Mesh::texture_path`); `encode` and
  /// `package` code the atlases as video, `track` writes them as images. Default off.
  bool enabled = false;
  VideoCodec codec = VideoCodec::av1;
  /// The atlas's longest side, texels (the other in proportion; both even), at most the
  /// reference frame's texture's. 0: that texture's, at most `kDefaultMaxTextureSide`.
  int size = 0;
  /// Target rate of the texture track, kbit/s (kMinVideoKbps .. kMaxVideoKbps, video/video.h).
  int bitrate_kbps = 2000;
  /// >= 0: constant quality at this quantizer (0 .. kMaxQuantizer) instead of a rate.
  int quantizer = -1;
  int speed = -1;    ///< Video encoder speed (VideoEncoderOptions::speed; -1 its default).
  BakeOptions bake;  ///< Re-baking (its size is the atlas's).
};

/// The sound track (docs/FORMAT.md, "Sound block"): a sound file's sound, resampled to 48 kHz
/// and coded as Opus, each group carrying its own time span.
struct SoundTrackOptions {
  /// The sound file (WAV, FLAC, Ogg Vorbis/Opus, MP3, ...: audio/sound.h); empty: no sound track.
  std::filesystem::path file;
  /// Where the input's frame 0 lies in the sound, seconds (negative: the sound starts after
  /// it). Sound missing before or after the frames is silence (warned).
  double offset = 0.0;
  /// Opus rate, kbit/s (kMinSoundKbps .. kMaxSoundKbps); 0: 48 mono, 80 stereo.
  int bitrate_kbps = 0;
};

/// How a run tracks and codes a sequence: what `encode`, `package` and `track` share.
struct PipelineOptions {
  TrackOptions track;  ///< Key-frame rules, remeshing and deformation.
  /// Frames per second of the output. 0: the sequence's own rate, else 30.
  double fps = 0.0;
  /// Largest distance of a decoded vertex from the tracked one, in the sequence's units.
  /// 0: `tolerance_share` of the reference frame's bounding-box diagonal.
  double tolerance = 0.0;
  /// The tolerance as a share of the diagonal, when `tolerance` is 0
  /// (0 .. kMaxToleranceShare, exclusive). Default `kDefaultToleranceShare`.
  double tolerance_share = kDefaultToleranceShare;
  int uv_bits = 12;  ///< UV quantization bits over the UVs' range (kMinUvBits .. kMaxUvBits).
  /// Smooth each tracked vertex's motion over time (binomial window of five frames within
  /// its group): along the surface freely, across it by at most `kSmoothNormalShare` of the
  /// tolerance (track/smooth.h). Default on.
  bool smooth_motion = true;
  TextureTrackOptions texture;
  SoundTrackOptions sound;
};

/// Throws UsageError naming the option (as the command line spells it: `--tolerance`, ...)
/// when a value is out of its range.
void check_options(const PipelineOptions& options);

/// The tolerance `options` code with for a reference frame of bounding-box diagonal
/// `diagonal`: `tolerance`, else `tolerance_share` of the diagonal.
double tolerance_of(const PipelineOptions& options, double diagonal);

/// The atlas size (width, height; even, at least kMinVideoSide) for an atlas of longest side
/// `size` (`TextureTrackOptions::size`) when the reference frame's texture is `width` x `height`.
std::pair<int, int> atlas_size(int size, int width, int height);

/// One step of a package's ladder: overrides of the run's options for one rendition.
struct Rendition {
  /// Key vertices as a share of the tracked key's (1: the tracked key itself; less: a coarser
  /// key bound to it, pipeline/rendition.h).
  double key_ratio = 1.0;
  double tolerance_share = kDefaultToleranceShare;  ///< Overrides `PipelineOptions::tolerance_share`.
  int texture_size = 1024;                          ///< Overrides `TextureTrackOptions::size`.
  int texture_kbps = 2000;                          ///< Overrides `TextureTrackOptions::bitrate_kbps`.
};

/// `base` with `step`'s overrides (its tolerance a share of the diagonal, `tolerance` 0).
PipelineOptions rendition_options(const PipelineOptions& base, const Rendition& step);

/// Four steps from about 8 to 1 Mbit/s in total on a 27 000-vertex capture (Liam;
/// docs/STREAMING.md).
std::vector<Rendition> default_ladder();

/// Parses a ladder, steps separated by commas, each
/// `key_ratio:tolerance_share:texture_size:texture_kbps` (for example
/// `1:2.5e-4:1024:6000,0.4:7.5e-4:512:600`); each value within the range of the option it
/// overrides. Throws UsageError naming the step.
std::vector<Rendition> parse_ladder(const std::string& text);

/// One step as `parse_ladder` reads it (the numbers in their shortest exact form), as the
/// manifest records it.
std::string ladder_step_text(const Rendition& rendition);

}  // namespace tempomesh
