// The sound stage: sound files in and out (libsndfile, WAV), resampling (soxr), and each
// segment's sound coded on its own as Opus.
#include "tempomesh/audio/opus.h"
#include "tempomesh/audio/sound.h"
#include "tempomesh/core/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

namespace tempomesh {
namespace {

/// A test signal: a tone sweeping 200 Hz .. 4 kHz, a second tone, and some noise; the second
/// channel a different mix (stereo must stay stereo).
Sound test_sound(int rate, int channels, double seconds) {
  Sound s;
  s.rate = rate;
  s.channels = channels;
  const auto n = static_cast<std::size_t>(seconds * rate);
  s.samples.resize(n * static_cast<std::size_t>(channels));
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  double phase = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    const double f = 200.0 * std::pow(20.0, std::fmod(t, 2.0) / 2.0);
    phase += 2.0 * std::numbers::pi * f / rate;
    const double a = 0.4 * std::sin(phase) + 0.1 * std::sin(2.0 * std::numbers::pi * 330.0 * t) + noise(rng);
    for (int c = 0; c < channels; ++c)
      s.samples[i * static_cast<std::size_t>(channels) + static_cast<std::size_t>(c)] =
          static_cast<float>(c == 0 ? a : 0.7 * a + 0.2 * std::sin(2.0 * std::numbers::pi * 550.0 * t));
  }
  return s;
}

Sound read_bytes(const std::vector<std::uint8_t>& bytes) {
  return decode_sound_file(bytes.data(), bytes.size(), "test.wav");
}

/// `s`'s samples [first, first + count) (all channels).
Sound span(const Sound& s, std::size_t first, std::size_t count) {
  Sound out{s.rate, s.channels, {}};
  const auto c = static_cast<std::size_t>(s.channels);
  out.samples.assign(s.samples.begin() + static_cast<std::ptrdiff_t>(first * c),
                     s.samples.begin() + static_cast<std::ptrdiff_t>((first + count) * c));
  return out;
}

TEST(Sound, AWavFileReadsBackWithinOneLevel) {
  const Sound s = test_sound(44100, 2, 0.5);
  const std::vector<std::uint8_t> wav = wav_bytes(s);
  ASSERT_EQ(wav.size(), 44 + s.samples.size() * 2);
  EXPECT_EQ(std::memcmp(wav.data(), "RIFF", 4), 0);
  const Sound back = read_bytes(wav);
  EXPECT_EQ(back.rate, 44100);
  EXPECT_EQ(back.channels, 2);
  ASSERT_EQ(back.samples.size(), s.samples.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < s.samples.size(); ++i)
    worst = std::max(worst, std::abs(static_cast<double>(back.samples[i]) - s.samples[i]));
  EXPECT_LE(worst, 0.5 / 32768.0 + 1e-9);
}

TEST(Sound, WhatIsNotSoundIsRefusedInOneLine) {
  const std::vector<std::uint8_t> text = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd', '\n'};
  EXPECT_THROW(read_bytes(text), DecodeError);
  EXPECT_THROW(read_bytes({}), DecodeError);
  // A WAV header that says 0 channels, and one that says 0 samples per second.
  std::vector<std::uint8_t> wav = wav_bytes(test_sound(8000, 1, 0.1));
  std::vector<std::uint8_t> no_channels = wav, no_rate = wav;
  no_channels[22] = no_channels[23] = 0;
  std::memset(no_rate.data() + 24, 0, 4);
  for (const auto* bad : {&no_channels, &no_rate}) {
    try {
      read_bytes(*bad);
      ADD_FAILURE() << "a broken header was read";
    } catch (const DecodeError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
      EXPECT_EQ(std::string(e.what()).rfind("test.wav: ", 0), 0u) << e.what();
    }
  }
  // Only its header: no samples.
  wav.resize(44);
  EXPECT_THROW(read_bytes(wav), DecodeError);
}

TEST(Sound, ResamplingKeepsLengthPitchAndLevel) {
  Sound tone{44100, 1, {}};
  for (int i = 0; i < 44100; ++i)
    tone.samples.push_back(static_cast<float>(0.5 * std::sin(2.0 * std::numbers::pi * 1000.0 * i / 44100.0)));
  const Sound r = resample(tone, kSoundRate);
  EXPECT_EQ(r.rate, kSoundRate);
  EXPECT_EQ(r.frames(), 48000u);
  // 1 kHz for a second: 2000 zero crossings; the level of a 0.5 sine, away from the ends.
  int crossings = 0;
  double power = 0.0;
  for (std::size_t i = 1000; i + 1000 < r.frames(); ++i) {
    crossings += (r.samples[i - 1] < 0) != (r.samples[i] < 0);
    power += static_cast<double>(r.samples[i]) * r.samples[i];
  }
  EXPECT_NEAR(crossings, 2000 * 46.0 / 48.0, 3);
  EXPECT_NEAR(10 * std::log10(power / static_cast<double>(r.frames() - 2000) / 0.125), 0.0, 0.05);
  // The same rate: the same sound.
  EXPECT_EQ(resample(r, kSoundRate).samples, r.samples);
  // Too short to give a sample at the new rate (fuzz_sound's find): none, no crash.
  const Sound tiny{524291, 1, {0.1f, 0.2f, 0.3f}};
  EXPECT_EQ(resample(tiny, kSoundRate).frames(), 0u);
}

TEST(SoundCoding, ASegmentDecodesToItsSpanInStepAndAtItsLevel) {
  for (int channels : {1, 2}) {
    const Sound s = test_sound(kSoundRate, channels, 3.0);
    SoundEncoder encoder(s);
    EXPECT_EQ(encoder.bitrate_kbps(), default_sound_kbps(channels));
    const std::size_t first = 30000, count = 57600;  // 1.2 s: 30 frames at 25 fps
    const SegmentSound coded = encoder.encode(static_cast<std::int64_t>(first), count, 12345);
    EXPECT_EQ(coded.first_sample, 12345u);
    EXPECT_EQ(coded.samples, count);
    EXPECT_GT(coded.skip, kSoundPreRoll);
    const std::vector<float> decoded = decode_segment_sound(coded, "test");
    ASSERT_EQ(decoded.size(), count * static_cast<std::size_t>(channels));
    const SoundComparison c = compare_sound(span(s, first, count), Sound{kSoundRate, channels, decoded}, 480);
    EXPECT_EQ(c.lag, 0) << channels << " channels";
    EXPECT_NEAR(c.level_db, 0.0, 0.5);
    EXPECT_GT(c.snr_db, 12.0);
    // Its rate: the target, with the pre-roll's and the last packet's overhead.
    std::size_t bytes = 0;
    for (const auto& p : coded.packets) bytes += p.size();
    const double kbps = 8e-3 * static_cast<double>(bytes) / (static_cast<double>(count) / kSoundRate);
    EXPECT_LT(kbps, 1.15 * encoder.bitrate_kbps()) << channels;
    EXPECT_GT(kbps, 0.6 * encoder.bitrate_kbps()) << channels;
  }
}

TEST(SoundCoding, SegmentsJoinWithoutAGapOrAClick) {
  // Three segments side by side, decoded and put end to end, against the same span coded as
  // one segment: no gap (the lengths add up, in step), and near each join the error is no
  // larger than where the one segment codes the same sound (no click).
  const Sound s = test_sound(kSoundRate, 1, 2.0);
  SoundEncoder encoder(s);
  const std::size_t spans[] = {1600, 40000, 19200};
  Sound joined{kSoundRate, 1, {}};
  std::size_t at = 8000;
  std::vector<std::size_t> joins;
  for (std::size_t n : spans) {
    const std::vector<float> d = decode_segment_sound(
        encoder.encode(static_cast<std::int64_t>(at), static_cast<std::uint32_t>(n), 0), "t");
    joined.samples.insert(joined.samples.end(), d.begin(), d.end());
    at += n;
    joins.push_back(joined.samples.size());
  }
  joins.pop_back();
  const Sound reference = span(s, 8000, joined.frames());
  const Sound whole{
      kSoundRate, 1,
      decode_segment_sound(encoder.encode(8000, static_cast<std::uint32_t>(joined.frames()), 0), "t")};
  const SoundComparison c = compare_sound(reference, joined, 480);
  EXPECT_LE(std::abs(c.lag), 48);  // 1 ms
  EXPECT_NEAR(c.level_db, 0.0, 0.5);
  EXPECT_GT(c.snr_db, compare_sound(reference, whole, 480).snr_db - 1.0);
  const auto error_db = [&](const Sound& decoded, std::size_t from, std::size_t to) {
    double e = 0.0, r = 0.0;
    for (std::size_t i = from; i < to; ++i) {
      e += std::pow(decoded.samples[i] - reference.samples[i], 2);
      r += std::pow(reference.samples[i], 2);
    }
    return 10 * std::log10(r / e);
  };
  for (std::size_t j : joins) {
    // 5 ms either side of the join.
    EXPECT_GT(error_db(joined, j - 240, j + 240), error_db(whole, j - 240, j + 240) - 3.0) << "join at " << j;
  }
}

TEST(SoundCoding, SoundBeyondTheFileIsSilence) {
  const Sound s = test_sound(kSoundRate, 1, 0.5);
  SoundEncoder encoder(s);
  const std::vector<float> after = decode_segment_sound(encoder.encode(48000, 9600, 0), "t");
  double peak = 0.0;
  for (float v : after) peak = std::max(peak, std::abs(static_cast<double>(v)));
  EXPECT_LT(peak, 1e-3);
  // Before the start: silence, then the sound.
  const std::vector<float> before = decode_segment_sound(encoder.encode(-4800, 9600, 0), "t");
  double early = 0.0, late = 0.0;
  for (std::size_t i = 0; i < 4000; ++i) early = std::max(early, std::abs(static_cast<double>(before[i])));
  for (std::size_t i = 5600; i < 9600; ++i) late = std::max(late, std::abs(static_cast<double>(before[i])));
  EXPECT_LT(early, 0.02);
  EXPECT_GT(late, 0.2);
}

TEST(SoundCoding, DamagedPacketsAndShortSegmentsAreRefused) {
  const Sound s = test_sound(kSoundRate, 2, 0.5);
  SoundEncoder encoder(s);
  SegmentSound coded = encoder.encode(0, 9600, 0);
  SegmentSound few = coded;
  few.packets.resize(few.packets.size() / 2);
  EXPECT_THROW(decode_segment_sound(few, "t"), DecodeError);
  SegmentSound odd = coded;
  odd.channels = 3;
  EXPECT_THROW(decode_segment_sound(odd, "t"), DecodeError);
  EXPECT_THROW(SoundEncoder(test_sound(44100, 1, 0.1)), Error);
  EXPECT_THROW(SoundEncoder(test_sound(kSoundRate, 3, 0.1)), Error);
  SoundEncoderOptions fast;
  fast.bitrate_kbps = 1000;
  EXPECT_THROW(SoundEncoder(s, fast), Error);
}

}  // namespace
}  // namespace tempomesh
