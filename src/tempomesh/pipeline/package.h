// Packaging for streaming (`tempomesh package`, docs/STREAMING.md): a sequence
// tracked once and coded at several renditions (a bit-rate ladder) that share
// its key-frame schedule, so that a player may switch at any group boundary;
// each rendition's groups written as files of their own (a geometry stream and
// a texture file per group) beside a manifest, for any static web server.
#pragma once

#include "tempomesh/io/sequence.h"
#include "tempomesh/pipeline/encode.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tempomesh {

/// One step of the ladder.
struct Rendition {
  /// Key vertices as a share of the tracked key's (1: the tracked key itself;
  /// less: a coarser key bound to it, pipeline/rendition.h).
  double key_ratio = 1.0;
  /// Tolerance as a share of the first frame's bounding-box diagonal.
  double tolerance_share = kDefaultToleranceShare;
  int texture_size = 1024;  ///< The atlas's longest side, texels (at most the input's).
  int texture_kbps = 2000;  ///< The texture track's rate, kbit/s.
};

/// Four steps from about 8 to 1 Mbit/s in total on a 27 000-vertex capture
/// (Liam; docs/STREAMING.md).
std::vector<Rendition> default_ladder();

/// Parses a ladder, steps separated by commas, each
/// `key_ratio:tolerance_share:texture_size:texture_kbps` (for example
/// `1:2.5e-4:1024:6000,0.4:7.5e-4:512:600`). Throws Error naming the step.
std::vector<Rendition> parse_ladder(const std::string& text);

/// One step as `parse_ladder` reads it (`key_ratio:tolerance_share:texture_size:texture_kbps`,
/// the numbers in their shortest exact form), as the manifest records it.
std::string ladder_step_text(const Rendition& rendition);

/// Options for `package_sequence`.
struct PackageOptions {
  TrackOptions track;  ///< One tracking for every rendition.
  std::vector<Rendition> ladder = default_ladder();
  /// A texture track in every rendition (every frame needs a texture).
  bool texture = false;
  VideoCodec codec = VideoCodec::av1;
  int speed = -1;  ///< Video encoder speed.
  BakeOptions bake;
  int uv_bits = 12;
  double fps = 0.0;  ///< 0: the sequence's own rate, else 30.
  bool smooth_motion = true;
};

/// What one rendition came to.
struct RenditionReport {
  double tolerance = 0.0;
  std::uint64_t geometry_bytes = 0, texture_bytes = 0;  ///< Of its segment files.
  double key_vertices = 0.0;                            ///< Mean over its groups.
  int texture_width = 0, texture_height = 0;
};

/// What `package_sequence` wrote.
struct PackageReport {
  std::size_t frames = 0, groups = 0;
  double fps = 0.0;
  std::vector<RenditionReport> renditions;
  std::vector<std::filesystem::path> files;  ///< Every file written, the manifest last.
  double seconds = 0.0;
};

/// Tracks `sequence` once and writes the package into `dir`:
/// `dir/manifest.json` and per rendition k `dir/rK/NNNNN.tmv` (group N's
/// geometry, a stream of its own) and `dir/rK/NNNNN.tmt` (its texture block).
/// All files are staged and moved into place at the end; on an error nothing
/// is left. `on_frame(i)` after frame i is tracked. Throws Error naming the frame.
///
/// For frames chosen from a longer input (`Sequence::selected`), the manifest carries a
/// chunk record and the defaults (tolerances, units, texture sizes) come from the input's
/// first frame, so that packages of consecutive chunks join (`concat_packages`).
PackageReport package_sequence(const Sequence& sequence, const std::filesystem::path& dir,
                               const PackageOptions& options = {},
                               const std::function<void(std::size_t)>& on_frame = {});

}  // namespace tempomesh
