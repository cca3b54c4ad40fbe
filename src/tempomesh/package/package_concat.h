// Joining packaged streams made apart: the packages of consecutive chunks of one long
// input (`tempomesh package --frames A-B`, one per cluster task) become one package
// whose groups run on. Nothing is decoded or coded again: every group's files are copied
// byte for byte (a group's geometry stream is numbered from its own frame 0, so it does
// not change when its group moves), each checked against its manifest's size and SHA-256
// on the way; only the manifest is made anew (docs/STREAMING.md, "Joining packages").
#pragma once

#include "tempomesh/package/manifest.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `concat_packages`.
struct PackageConcatOptions {
  /// Called after each file is copied with the number copied so far and the total.
  std::function<void(std::size_t, std::size_t)> on_file;
};

/// One input of a join.
struct PackageConcatPart {
  std::string name;             ///< Its manifest's path.
  std::size_t first_frame = 0;  ///< Its frame 0 in the joined package.
  std::size_t frames = 0, groups = 0;
  ChunkInfo chunk;  ///< Its chunk record.
};

/// What `concat_packages` wrote.
struct PackageConcatResult {
  PackageManifest manifest;  ///< The joined package's.
  std::vector<PackageConcatPart> parts;
  std::vector<std::filesystem::path> files;  ///< Every file written, the manifest last.
  std::uint64_t bytes = 0;                   ///< Of all of them.
};

/// Joins the packages `inputs` (folders holding a manifest.json, or manifests), in order,
/// into the folder `output`: `output/manifest.json` and per rendition `output/rK/NNNNN.tmv`
/// (and `.tmt`), group N numbered across the join. Every file is staged beside its place
/// and renamed only when all are written: on an error nothing is left, and files that
/// existed are replaced only by a whole package.
///
/// Every input's manifest must carry a chunk record (a package of part of an input), and
/// the inputs must agree on what applies to all their frames: frames per second, units, and
/// rendition by rendition its id, tolerance, ladder step and texture track (codec and
/// picture size). Each chunk must start at the input frame where the one before ends
/// (first + frames x step): a gap, an overlap or chunks out of order are refused, naming
/// both. The joined manifest's groups, rates and bounding box are recomputed from the parts;
/// its chunk record covers all their frames; it must be one `parse_manifest` reads (its size
/// and rates within the limits), which is checked before any file is copied. Inputs of a
/// newer manifest minor version than `kManifestVersion` are refused (their fields would be
/// lost). The output may not be one of the inputs.
///
/// Throws Error (DecodeError for a damaged input: a bad manifest, a file whose size or
/// SHA-256 is not its manifest's) naming the input and the problem.
PackageConcatResult concat_packages(const std::vector<std::filesystem::path>& inputs,
                                    const std::filesystem::path& output,
                                    const PackageConcatOptions& options = {});

}  // namespace tempomesh
