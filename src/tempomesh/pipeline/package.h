// Packaging for streaming (`tempomesh package`, docs/STREAMING.md): a sequence
// tracked once and coded at several renditions (a bit-rate ladder) that share
// its key-frame schedule, so that a player may switch at any group boundary;
// each rendition's groups written as files of their own (a geometry stream and
// a texture file per group) beside a manifest, for any static web server.
#pragma once

#include "tempomesh/io/sequence.h"
#include "tempomesh/package/manifest.h"
#include "tempomesh/pipeline/options.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `package_sequence`: the run's (one tracking for every rendition), and the
/// ladder, each step's overrides of them (pipeline/options.h). With
/// `run.texture.enabled`, a texture track in every rendition (every frame needs a texture).
struct PackageOptions {
  PipelineOptions run;
  std::vector<Rendition> ladder = default_ladder();
  /// The direction the performer faces (`--front`; horizontal, any length); none: estimated
  /// from the first third of a second of tracked frames (`estimate_front`), recorded when found.
  std::optional<Vec3> front;
};

/// `--front`'s text: an axis ("+z", "-z", "+x", "-x") or a horizontal direction "x,z" or
/// "x,0,z" in the stream's coordinates (+Y up). Throws UsageError naming what is wrong.
Vec3 parse_front(const std::string& text);

/// The front of a package from its tracked frames' estimates (`estimate_front`, each frame's
/// weighted by its confidence): their mean direction, or none where the estimates are
/// missing or disagree (the mean's length under half their weight).
class FrontEstimator {
 public:
  void add(const Mesh& frame);
  [[nodiscard]] std::optional<Vec3> front() const;

 private:
  Vec3 sum_ = Vec3::Zero();
  double weight_ = 0.0;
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
  std::optional<PackageManifest::Front> front;  ///< As the manifest records it.
  std::vector<std::filesystem::path> files;     ///< Every file written, the manifest last.
  double seconds = 0.0;
};

/// Tracks `sequence` once and writes the package into `dir`:
/// `dir/manifest.json` and per rendition k `dir/rK/NNNNN.tmv` (group N's
/// geometry, a stream of its own) and `dir/rK/NNNNN.tmt` (its texture block).
/// All files are staged and moved into place at the end; on an error nothing
/// is left. `on_frame(n)` after each frame is read and tracked, with the frames so far.
/// Throws Error naming the frame.
///
/// For frames chosen from a longer input (`Sequence::selected`), the manifest carries a
/// chunk record and the defaults (tolerances, units, texture sizes) come from the input's
/// first frame, so that packages of consecutive chunks join (`concat_packages`).
PackageReport package_sequence(const Sequence& sequence, const std::filesystem::path& dir,
                               const PackageOptions& options = {},
                               const std::function<void(std::size_t)>& on_frame = {});

/// Whether `dir` holds a whole package of exactly `chunk` (frames chosen from a longer input)
/// coded with `options`: its manifest's chunk record, frames, ladder steps and texture track
/// (or none) are this run's, and every file it lists is there at its size (a retried cluster
/// task's finished work: the manifest is renamed into place after every other file).
bool finished_package(const std::filesystem::path& dir, const Sequence& chunk, const PackageOptions& options);

}  // namespace tempomesh
