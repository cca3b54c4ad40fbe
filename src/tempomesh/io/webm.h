// WebM (Matroska) files: a video track (AV1 or VP9) and an Opus sound track in one file that
// ordinary players open (browsers, VLC, ffmpeg). The layout of the EBML elements is written here
// alone; what goes in (packets, codec set-ups) comes from the video and sound stages.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace tempomesh {

/// A WebM track's description.
struct WebmTrack {
  /// Matroska's codec id: "V_AV1", "V_VP9" (video) or "A_OPUS" (sound).
  std::string codec_id;
  /// The codec's set-up: AV1's av1C record (video/video.h's `av1_codec_configuration`), Opus's
  /// OpusHead (`opus_head`); empty for VP9.
  std::vector<std::uint8_t> codec_private;
  int width = 0, height = 0;  ///< Video: the picture size.
  int channels = 0;           ///< Sound: channels, at 48 kHz.
  /// Sound: nanoseconds the decoder drops from the start (Opus's pre-skip), and before a seek
  /// (Opus's 80 ms pre-roll).
  std::uint64_t codec_delay_ns = 0, seek_preroll_ns = 0;
};

/// One frame or packet of a track, at its presentation time.
struct WebmBlock {
  std::uint64_t time_ns = 0;
  bool key = true;
  std::vector<std::uint8_t> data;
};

/// OpusHead (RFC 7845 section 5.1, mapping family 0): `channels` (1 or 2), `pre_skip` samples at
/// 48 kHz.
std::vector<std::uint8_t> opus_head(int channels, std::uint16_t pre_skip);

/// A WebM file's bytes: `video` (when given) and `sound` (when given) with their blocks in time
/// order, clusters starting at each video key frame (at most 30 s apart), timestamps in
/// milliseconds, `duration_s` in the segment's info. Throws Error on a block out of order or a
/// first video block that is not a key frame.
std::vector<std::uint8_t> webm_bytes(const std::optional<WebmTrack>& video,
                                     const std::vector<WebmBlock>& video_blocks,
                                     const std::optional<WebmTrack>& sound,
                                     const std::vector<WebmBlock>& sound_blocks, double duration_s);

}  // namespace tempomesh
