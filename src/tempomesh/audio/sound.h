// Sound in memory: reading a sound file (WAV, FLAC, Ogg Vorbis or Opus, MP3 and the other
// formats libsndfile reads), resampling it (soxr), and writing a WAV file. The sound track of
// a stream is coded by audio/opus.h from sound at the track's rate (codec/stream.h's
// kSoundRate, 48 kHz).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh {

/// The file `tempomesh decode` writes a stream's sound to, in its output folder.
inline constexpr const char* kDecodedSoundName = "audio.wav";

/// Sound as samples: `channels` interleaved floats per sample frame, nominally in [-1, 1].
struct Sound {
  int rate = 0;  ///< Sample frames per second.
  int channels = 0;
  std::vector<float> samples;  ///< Interleaved: frame i's channel c is samples[i * channels + c].
  /// Sample frames (per channel).
  [[nodiscard]] std::size_t frames() const {
    return channels > 0 ? samples.size() / static_cast<std::size_t>(channels) : 0;
  }
  [[nodiscard]] double seconds() const { return rate > 0 ? static_cast<double>(frames()) / rate : 0.0; }
};

/// Rates a sound file may have (samples per second): what a resampler takes sensibly.
inline constexpr int kMinSoundFileRate = 1000, kMaxSoundFileRate = 768000;
/// Channels a sound file may have; more than kMaxSoundChannels (codec/stream.h) are refused
/// when coding (mix them down first).
inline constexpr int kMaxSoundFileChannels = 64;
/// Most samples (all channels) a sound file may decode to: 2^28 floats (1 GiB; 46 minutes of
/// stereo at 48 kHz).
inline constexpr std::size_t kMaxSoundSamples = std::size_t{1} << 28;

/// The sound in the `size` bytes at `bytes`, a sound file's contents (any format libsndfile 1.2 reads: WAV,
/// AIFF, FLAC, Ogg Vorbis, Ogg Opus, MP3, ...), decoded to floats at its own rate. Throws DecodeError
/// starting with `name` when the bytes are not sound libsndfile reads, or say 0 channels, a rate outside
/// [kMinSoundFileRate, kMaxSoundFileRate], no samples, or more than kMaxSoundSamples.
Sound decode_sound_file(const std::uint8_t* bytes, std::size_t size, const std::string& name);

/// `decode_sound_file` of the file at `path`, read whole (core/files.h's `read_regular_file`: a FIFO,
/// a device or a folder is refused, never waited on). Throws IoError or DecodeError naming it.
Sound read_sound(const std::filesystem::path& path);

/// `sound` at `rate` (soxr's high quality: a linear-phase filter passing 0.91 of the lower
/// Nyquist frequency); the length is round(frames x rate / sound.rate). The same sound when
/// the rates agree.
Sound resample(const Sound& sound, int rate);

/// A WAV file's bytes (RIFF, 16-bit PCM, little-endian) of `sound`: each sample x as the
/// nearest of round(32768 x), clipped to -32768 .. 32767 (what libsndfile reads back as /32768).
std::vector<std::uint8_t> wav_bytes(const Sound& sound);

/// How a sound compares with a reference (`compare_sound`).
struct SoundComparison {
  long lag = 0;             ///< Samples `test` lags `reference` by (the cross-correlation's peak).
  double level_db = 0.0;    ///< RMS level of `test` over `reference`'s, dB (after the lag).
  double snr_db = 0.0;      ///< Reference power over the difference's (after the lag), dB.
  std::size_t samples = 0;  ///< Compared, per channel.
};

/// Compares `test` with `reference` (same rate and channels; the first channel's) over their
/// common length: the lag within +-`max_lag` samples where they correlate most, and at it the
/// level and signal-to-noise ratio. Throws Error when the rates or channels differ.
SoundComparison compare_sound(const Sound& reference, const Sound& test, long max_lag);

}  // namespace tempomesh
