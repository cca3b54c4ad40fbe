// Writing a packaged stream (docs/STREAMING.md) from its renditions' streams: each
// rendition's segments become files of their own, a geometry stream and a texture block per
// group at the package's file layout (package/manifest.h), beside a manifest that lists them
// with their sizes and SHA-256. Nothing is decoded or coded again (StreamReader's
// segment_files). Every file is staged beside its place and renamed only when all are
// written. `tempomesh package` (pipeline/package.h) codes the renditions and calls this.
#pragma once

#include "tempomesh/codec/stream.h"
#include "tempomesh/package/manifest.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// One rendition to write: a whole stream of all the package's frames.
struct PackageRenditionStream {
  std::filesystem::path stream;  ///< The rendition's .tmv (one segment per group).
  std::string ladder_step;       ///< The ladder step it was coded at (the manifest records it).
};

/// What the manifest says of the whole package.
struct PackageDescription {
  std::string generator = "tempomesh package";
  double fps = 0.0;
  std::string units;
  std::optional<ChunkInfo> chunk;               ///< Frames of a longer input (`tempomesh package --frames`).
  std::optional<PackageManifest::Front> front;  ///< Where the performer faces (none: unknown).
};

/// What `write_package` wrote.
struct PackageWritten {
  PackageManifest manifest;
  std::vector<std::filesystem::path> files;  ///< Every file written, the manifest last.
};

/// Writes the package of `renditions` (rendition k from `renditions[k]`, its id
/// `rendition_id(k)`) into `dir`. The renditions must share one key-frame schedule (their
/// segments start at the same frames). The manifest's groups and bounding boxes are the first
/// rendition's decoded frames'; its tolerances and texture tracks are the streams' headers';
/// it is checked to read back (`parse_manifest`) before it is written. Throws Error (a
/// schedule that differs, a manifest a reader would refuse) or DecodeError (a damaged stream);
/// nothing is then left in `dir`.
PackageWritten write_package(const std::filesystem::path& dir,
                             const std::vector<PackageRenditionStream>& renditions,
                             const PackageDescription& description);

}  // namespace tempomesh
