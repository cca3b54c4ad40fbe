// A packaged stream's manifest (docs/STREAMING.md, docs/schema/manifest.schema.json):
// what it holds, read from JSON with every field checked, and written back. `tempomesh
// package` (pipeline/package.h) writes one, `tempomesh concat` (package/package_concat.h)
// joins several, the readers (package/package_reader.h, web/src/player.mjs) read it.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/core/mesh.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// The newest manifest format version: 1.1 adds the chunk record and each rendition's ladder
/// step, 1.2 the sound track, 1.3 the performer's front. A manifest is written as the oldest
/// that holds what it uses (1.1 without a sound track or a front); a reader reads every 1.x.
inline constexpr const char* kManifestVersion = "1.3";

/// The longest manifest read (bytes); `parse_manifest` refuses longer ones.
inline constexpr std::size_t kMaxManifestBytes = 16u << 20;
/// The most frames a manifest may hold (as the stream format's frame numbers; 6.5 days at
/// 30 fps), so that no sum of group lengths wraps and no reader sizes a list by a lie.
inline constexpr std::uint64_t kMaxPackageFrames = std::uint64_t{1} << 24;
/// The most groups a manifest may hold.
inline constexpr std::size_t kMaxPackageGroups = 1000000;

/// One file of a package, as the manifest lists it.
struct PackageFile {
  std::string url;  ///< Relative to the manifest.
  std::uint64_t bytes = 0;
  std::string sha256;  ///< Lower-case hex.
};

/// What a manifest says.
struct PackageManifest {
  std::string version = kManifestVersion;
  std::string generator;  ///< The program that wrote it (may be empty).
  std::size_t frames = 0;
  double fps = 0.0;
  std::string units;                                      ///< "mm", "m", ... or empty.
  Vec3 bbox_min = Vec3::Zero(), bbox_max = Vec3::Zero();  ///< Over rendition 0's frames.
  /// 1.1: which frames of a longer input the package holds (`tempomesh package --frames`),
  /// as a stream's chunk record (codec/stream.h); none for a whole input.
  std::optional<ChunkInfo> chunk;
  struct Group {
    std::size_t first_frame = 0, frames = 0;
    Vec3 bbox_min = Vec3::Zero(), bbox_max = Vec3::Zero();  ///< Rendition 0's frames of the group.
  };
  std::vector<Group> groups;
  struct Rendition {
    std::string id;  ///< `rK`: also its folder.
    /// Bits per second: the largest of its groups' (its files' bits over the group's
    /// duration), over the whole sequence, of the geometry alone, of the texture alone.
    std::uint64_t bandwidth_bps = 0, average_bandwidth_bps = 0, geometry_bps = 0, texture_bps = 0;
    double tolerance = 0.0;          ///< Largest distance of a decoded vertex from the tracked one.
    std::uint64_t key_vertices = 0;  ///< The mean over its groups, rounded.
    /// 1.1: the ladder step it was coded at, as `--ladder` takes it
    /// (`key_ratio:tolerance_share:texture_size:texture_kbps`); may be empty.
    std::string ladder_step;
    bool texture = false;  ///< A texture track: then the fields below and `texture_files`.
    std::string texture_codec, webcodecs_codec;  ///< "av1" or "vp9"; WebCodecs' codec string.
    int texture_width = 0, texture_height = 0;
    std::vector<PackageFile> geometry, texture_files;  ///< One per group.
    std::vector<std::uint64_t> group_key_vertices;     ///< One per group.
  };
  std::vector<Rendition> renditions;
  /// 1.2: the sound track, one for every rendition (sound does not switch with bandwidth):
  /// per group its sound block (docs/FORMAT.md, "Sound block"), as the stream holds it.
  struct Sound {
    std::string codec = "opus", webcodecs_codec = "opus";
    int channels = 0;
    int rate = kSoundRate;
    std::uint64_t bps = 0;           ///< Over the whole sequence.
    std::vector<PackageFile> files;  ///< One per group.
  };
  std::optional<Sound> sound;
  /// 1.3: the direction the performer faces at the start (a player opens on it), in the
  /// stream's coordinates: unit, at right angles to +Y.
  struct Front {
    Vec3 direction = Vec3::UnitZ();
    std::string source;  ///< "estimated" (core/facing.h, from the first second) or "given" (--front).
  };
  std::optional<Front> front;
};

/// Parses and checks a manifest: its version (1.x), groups that tile the frames in order,
/// one geometry file (and a texture file with a track) per group in every rendition, URLs
/// without `..`, a chunk record that fits its input, counts and sizes within limits, every
/// field the schema requires of the type it names. Throws DecodeError starting with `name`
/// on anything else.
PackageManifest parse_manifest(const std::string& json, const std::string& name);

/// A package's manifest file: `path` itself, or `path/manifest.json` when `path` is a folder.
std::filesystem::path manifest_path(const std::filesystem::path& path);

// The package's file layout (docs/STREAMING.md), spelled here alone: `manifest.json`, and per
// rendition k a folder `rK` holding group N's files `NNNNN.tmv` (its geometry) and `NNNNN.tmt`
// (its texture block), and with a sound track a folder `audio` holding group N's `NNNNN.tma`
// (its sound block), shared by the renditions.

/// The manifest's name in a package's folder: "manifest.json".
inline constexpr const char* kManifestName = "manifest.json";

/// The id of rendition `k`, also its folder's name: "r0", "r1", ...
std::string rendition_id(std::size_t k);

/// Which of a group's files.
enum class GroupFile { geometry, texture };

/// Group `group`'s file of rendition `rendition` (its id), relative to the manifest:
/// "r0/00012.tmv" for its geometry, "r0/00012.tmt" for its texture block.
std::string group_file_url(const std::string& rendition, std::size_t group, GroupFile file);

/// Group `group`'s sound file, relative to the manifest: "audio/00012.tma".
std::string sound_file_url(std::size_t group);

/// The files that a package of `renditions` renditions written into `folder` may replace:
/// its manifest and every group file already in its rendition folders (how many groups a
/// package has is known only once it is written). For a run's check of its outputs.
std::vector<std::filesystem::path> package_files(const std::filesystem::path& folder, std::size_t renditions);

/// Reads and parses the manifest of the package at `path` (its folder or its manifest
/// file; `manifest_path`). Throws IoError or DecodeError naming the file.
PackageManifest read_manifest(const std::filesystem::path& path);

/// Checks that `bytes`, read for `file`, are its size and SHA-256. Throws DecodeError
/// starting with `what` ("... has N bytes, the manifest says M", "... does not match its
/// SHA-256 (damaged)").
void check_package_file(const std::string& bytes, const PackageFile& file, const std::string& what);

/// Sets every rendition's bit rates and mean key vertices from its files' sizes (the sound
/// track's counted in each), the groups' lengths and the rate (what `write_manifest` writes;
/// docs/STREAMING.md).
void update_rates(PackageManifest& manifest);

/// The version a manifest is written as: the oldest that holds what it uses ("1.3" with a
/// front, "1.2" with a sound track, else "1.1"), whatever `manifest.version` says (that is
/// the version it was read as).
const char* manifest_version(const PackageManifest& manifest);

/// The manifest as JSON text (with the groups' `start_s` and `duration_s` from their frames
/// and the rate, and the version `manifest_version` gives), as `parse_manifest` reads it back.
std::string write_manifest(const PackageManifest& manifest);

}  // namespace tempomesh
