// A stream's or a package's texture track and sound as one WebM file (io/webm.h), which
// ordinary players open: the texture atlas as it was coded (AV1 or VP9, no picture decoded or
// coded again) and the sound, decoded and coded again as one Opus track (a stream's sound is
// coded group by group, each with its own pre-roll, which one Opus track cannot carry).
#pragma once

#include "tempomesh/pipeline/source.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tempomesh {

/// What `webm_of` put in the file.
struct WebmExport {
  std::vector<std::uint8_t> bytes;
  std::size_t first_frame = 0, frames = 0;  ///< The whole groups it holds.
  bool video = false, sound = false;
  int sound_kbps = 0;  ///< The Opus rate it coded the sound at.
};

/// The texture track and the sound of the groups that hold frames [first, last] (whole groups:
/// the video of a group starts at its key frame), from the first group's first frame on. Throws
/// Error when the source has neither a texture track nor a sound track, DecodeError on damage.
WebmExport webm_of(FrameSource& source, std::size_t first, std::size_t last);

}  // namespace tempomesh
