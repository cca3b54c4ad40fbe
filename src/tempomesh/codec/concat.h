// Joining streams encoded apart: the chunks of one long input (`tempomesh
// encode --frames A-B`, one per cluster task) become one stream whose frames
// and segments run on. Nothing is decoded or coded again: each segment's
// payload is copied byte for byte and only its 28-byte header (segment number,
// first frame, header checksum) is rewritten; the index, the header and the
// chunk record are made anew (docs/FORMAT.md, "Joining chunks").
#pragma once

#include "tempomesh/codec/stream.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tempomesh {

/// Options for `concat_streams`.
struct ConcatOptions {
  /// Called after each segment is copied with the number copied so far and the total.
  std::function<void(std::size_t, std::size_t)> on_segment;
};

/// One input of a join.
struct ConcatPart {
  std::string name;
  std::uint32_t first_frame = 0;  ///< Its frame 0 in the joined stream.
  std::uint32_t frames = 0, segments = 0;
  ChunkInfo chunk;  ///< Its chunk record.
};

/// What `concat_streams` wrote.
struct ConcatResult {
  StreamInfo info;  ///< The joined stream's header (and chunk record).
  std::vector<ConcatPart> parts;
  std::uint64_t bytes = 0;  ///< Of the joined file.
};

/// Joins `inputs`, in order, into `output` (written through a temporary beside it and
/// renamed on success, so an existing file is only replaced by a whole stream).
///
/// Every input must be a whole, indexed stream with a chunk record (format 1.2), and the
/// inputs must agree on what the header says of all their frames: format minor version,
/// UVs, texture track (codec and picture size), frames per second, tolerance, units, and the
/// chunk records' step and input length. Each chunk must start at the input frame where the
/// previous one ends (first + frames x step): a gap, an overlap or chunks out of order are
/// refused, naming both chunks and their input frames. Every segment's checksums are
/// verified as it is copied. The joined stream's chunk record covers all the inputs' frames.
///
/// Throws Error (DecodeError for a damaged input) naming the input and the problem; the
/// output is then left as it was.
ConcatResult concat_streams(const std::vector<std::filesystem::path>& inputs,
                            const std::filesystem::path& output, const ConcatOptions& options = {});

/// Checks that `chunks` (in order) tile their input: same step and input length, each
/// starting where the previous ends. Throws Error naming `names[i]` and the input frames.
void check_chunks_tile(const std::vector<ChunkInfo>& chunks, const std::vector<std::uint32_t>& frames,
                       const std::vector<std::string>& names);

}  // namespace tempomesh
