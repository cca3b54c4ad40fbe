// Reading a packaged stream (docs/STREAMING.md) from a folder or over HTTP,
// group by group: only the files of the groups asked for are fetched, each
// checked against the manifest's size and SHA-256.
#pragma once

#include "tempomesh/core/image.h"
#include "tempomesh/core/mesh.h"
#include "tempomesh/package/manifest.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace tempomesh {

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
  /// Inside `decode`'s sink: the tolerance of the group stream the frame came from (its
  /// header's: the largest distance of a decoded vertex from the encoder's input); 0 before.
  [[nodiscard]] double stream_tolerance() const;
  /// Inside `decode`'s sink: the units the group stream's header names ("mm", ...; may be empty).
  [[nodiscard]] const std::string& stream_units() const;

  /// Decodes frames [first, last] of rendition `rendition`: fetches the groups
  /// that hold them (geometry, and with `textures` their texture files), checks
  /// each file's size and hash, and calls `sink(frame, mesh, picture)` per
  /// frame (`picture` null without textures). Throws DecodeError naming the
  /// group and file on damage.
  void decode(std::size_t rendition, std::size_t first, std::size_t last, bool textures,
              const std::function<void(std::size_t, const Mesh&, const Image*)>& sink);

 private:
  PackageReader();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tempomesh
