// Reading a packaged stream (docs/STREAMING.md) from a folder or over HTTP, group by group:
// only the files of the groups asked for are fetched, each checked against the manifest's
// size and SHA-256. pipeline/source.h decodes them (with a .tmv's) into frames and pictures.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/package/manifest.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// One group's files, fetched and checked.
struct PackageGroup {
  StreamReader geometry;                  ///< The group's geometry stream (its frames from 0).
  std::optional<SegmentTexture> texture;  ///< Its texture block, when asked for and there.
};

/// A package opened from `DIR`, `DIR/manifest.json` or
/// `http://host[:port]/path/manifest.json`.
class PackageReader {
 public:
  /// Fetches and parses the manifest. Throws IoError (unreachable, HTTP error)
  /// or DecodeError (a bad manifest) naming the source.
  static PackageReader open(const std::string& source);
  ~PackageReader();
  PackageReader(PackageReader&&) noexcept;
  PackageReader& operator=(PackageReader&&) noexcept;

  [[nodiscard]] const PackageManifest& manifest() const;
  /// Every byte read so far: the manifest and the group files.
  [[nodiscard]] std::uint64_t bytes_fetched() const;
  /// Group `group`'s files of rendition `rendition`, fetched and checked against the
  /// manifest (size, SHA-256, frames): its geometry stream, and with `textures` and a texture
  /// track its texture block. Throws Error (no such rendition or group) or DecodeError naming
  /// the group and file on damage. (pipeline/source.h decodes them.)
  [[nodiscard]] PackageGroup fetch_group(std::size_t rendition, std::size_t group, bool textures);
  /// Group `group`'s sound (manifest 1.2 with a sound track), fetched and checked against the
  /// manifest (size, SHA-256) and the group (its frames). Throws Error (no sound track, no such
  /// group) or DecodeError naming the group and file on damage.
  [[nodiscard]] SegmentSound fetch_sound(std::size_t group);

 private:
  PackageReader();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tempomesh
