// The sound track's coding (docs/FORMAT.md, "Sound block"): each segment's time span coded
// as Opus (libopus, RFC 6716) on its own, with a fresh encoder, so that a decoder starting at
// any segment gives its sound from its first sample. The encoder is fed a pre-roll of the
// sound before the span (kSoundPreRoll) besides its own delay; the decoder decodes the
// segment's packets with a fresh decoder and drops the first `skip` samples.
#pragma once

#include "tempomesh/audio/sound.h"
#include "tempomesh/codec/stream.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tempomesh {

/// Samples of sound before a segment's span that its block codes and its decoder throws away
/// besides the encoder's delay (20 ms: one packet). Encoder and decoder both start fresh, so
/// nothing has to converge (RFC 7845's 80 ms is for joining a continuous stream mid-way); the
/// pre-roll keeps the onset of the coded sound (a step from silence) out of the span.
inline constexpr std::uint32_t kSoundPreRoll = 960;
/// Samples one packet codes (20 ms at 48 kHz, Opus's default frame).
inline constexpr std::uint32_t kSoundPacketSamples = 960;
/// Bit rates a sound track takes, kbit/s (all channels; libopus's range is 6..510).
inline constexpr int kMinSoundKbps = 6, kMaxSoundKbps = 510;

/// The default bit rate for `channels` channels, kbit/s: 48 mono, 80 stereo (fullband speech
/// and music at good quality, Opus's own advice; with each segment's pre-roll, under 96 kbit/s).
int default_sound_kbps(int channels);

/// Options for `SoundEncoder`.
struct SoundEncoderOptions {
  int bitrate_kbps =
      0;  ///< Target rate, kbit/s (kMinSoundKbps .. kMaxSoundKbps); 0: `default_sound_kbps`. Constrained VBR.
  int complexity = 10;  ///< libopus's complexity, 0 (fastest) .. 10 (best).
};

/// Codes spans of one sound (at kSoundRate, 1 or 2 channels) segment by segment.
class SoundEncoder {
 public:
  /// Throws Error on a sound not at kSoundRate or not of 1 or 2 channels, or a rate out of range.
  SoundEncoder(const Sound& sound, const SoundEncoderOptions& options = {});
  ~SoundEncoder();
  SoundEncoder(const SoundEncoder&) = delete;
  SoundEncoder& operator=(const SoundEncoder&) = delete;

  /// The `count` samples from sample `first` of the sound (which may lie before its start or
  /// past its end: silence there), coded on their own; `first_sample` is where they lie in the
  /// stream's sound (`SegmentSound::first_sample`).
  SegmentSound encode(std::int64_t first, std::uint32_t count, std::uint64_t first_sample);
  [[nodiscard]] int bitrate_kbps() const;
  [[nodiscard]] int channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A segment's samples, decoded (interleaved, `sound.samples x sound.channels` floats): its
/// packets through a fresh decoder, the first `skip` samples dropped. Throws DecodeError
/// starting with `what` on a packet the decoder refuses, or too few samples.
std::vector<float> decode_segment_sound(const SegmentSound& sound, const std::string& what);

}  // namespace tempomesh
