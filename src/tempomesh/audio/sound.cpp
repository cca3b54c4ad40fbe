#include "tempomesh/audio/sound.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"

#include <sndfile.h>
#include <soxr.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

namespace tempomesh {
namespace {

/// libsndfile's virtual I/O over bytes in memory.
struct MemoryFile {
  const std::uint8_t* data = nullptr;
  sf_count_t size = 0, at = 0;
};

sf_count_t mem_length(void* user) { return static_cast<MemoryFile*>(user)->size; }
sf_count_t mem_seek(sf_count_t offset, int whence, void* user) {
  auto* m = static_cast<MemoryFile*>(user);
  const sf_count_t base = whence == SEEK_CUR ? m->at : whence == SEEK_END ? m->size : 0;
  if (offset < -base || offset > m->size - base) return -1;
  m->at = base + offset;
  return m->at;
}
sf_count_t mem_read(void* out, sf_count_t count, void* user) {
  auto* m = static_cast<MemoryFile*>(user);
  const sf_count_t n = std::clamp<sf_count_t>(count, 0, m->size - m->at);
  if (n > 0) std::memcpy(out, m->data + m->at, static_cast<std::size_t>(n));
  m->at += n;
  return n;
}
sf_count_t mem_write(const void*, sf_count_t, void*) { return 0; }
sf_count_t mem_tell(void* user) { return static_cast<MemoryFile*>(user)->at; }

struct SndfileCloser {
  void operator()(SNDFILE* f) const { sf_close(f); }
};

}  // namespace

Sound decode_sound_file(const std::uint8_t* bytes, std::size_t size, const std::string& name) {
  if (size == 0) throw DecodeError(name + ": an empty file, not sound");
  MemoryFile m{bytes, static_cast<sf_count_t>(size), 0};
  SF_VIRTUAL_IO io{mem_length, mem_seek, mem_read, mem_write, mem_tell};
  SF_INFO info{};
  std::unique_ptr<SNDFILE, SndfileCloser> file(sf_open_virtual(&io, SFM_READ, &info, &m));
  if (!file)
    throw DecodeError(name + ": not a sound file this build reads (WAV, FLAC, Ogg Vorbis/Opus, MP3, ...): " +
                      sf_strerror(nullptr));
  if (info.channels < 1 || info.channels > kMaxSoundFileChannels)
    throw DecodeError(name + ": a sound of " + std::to_string(info.channels) + " channels (1.." +
                      std::to_string(kMaxSoundFileChannels) + " are read)");
  if (info.samplerate < kMinSoundFileRate || info.samplerate > kMaxSoundFileRate)
    throw DecodeError(name + ": a sample rate of " + std::to_string(info.samplerate) + " Hz (" +
                      std::to_string(kMinSoundFileRate) + ".." + std::to_string(kMaxSoundFileRate) +
                      " are read)");
  Sound sound;
  sound.rate = info.samplerate;
  sound.channels = info.channels;
  // Read in blocks rather than trusting the header's length (a compressed file's may be wrong).
  const auto channels = static_cast<std::size_t>(info.channels);
  constexpr sf_count_t kBlock = 16384;
  std::vector<float> block(static_cast<std::size_t>(kBlock) * channels);
  for (;;) {
    const sf_count_t n = sf_readf_float(file.get(), block.data(), kBlock);
    if (n <= 0) break;
    const std::size_t values = static_cast<std::size_t>(n) * channels;
    if (sound.samples.size() + values > kMaxSoundSamples)
      throw DecodeError(name + ": longer than " + std::to_string(kMaxSoundSamples / channels / sound.rate) +
                        " s, the longest sound read");
    sound.samples.insert(sound.samples.end(), block.begin(),
                         block.begin() + static_cast<std::ptrdiff_t>(values));
  }
  if (sf_error(file.get()) != SF_ERR_NO_ERROR && sound.samples.empty())
    throw DecodeError(name + ": " + sf_strerror(file.get()));
  if (sound.samples.empty()) throw DecodeError(name + ": no samples");
  // A decoder may hand over non-finite values for damaged data: silence instead.
  for (float& v : sound.samples)
    if (!std::isfinite(v)) v = 0.0f;
  return sound;
}

Sound read_sound(const std::filesystem::path& path) {
  const std::string bytes = read_regular_file(path);
  return decode_sound_file(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), path.string());
}

Sound resample(const Sound& sound, int rate) {
  if (rate <= 0 || sound.rate <= 0 || sound.channels <= 0)
    throw Error("resample: a rate or channel count of 0");
  if (rate == sound.rate) return sound;
  Sound out;
  out.rate = rate;
  out.channels = sound.channels;
  const std::size_t in_frames = sound.frames();
  const double out_length = static_cast<double>(in_frames) * rate / static_cast<double>(sound.rate);
  if (out_length * sound.channels > static_cast<double>(kMaxSoundSamples))
    throw DecodeError("resample: " + std::to_string(in_frames) + " samples at " + std::to_string(sound.rate) +
                      " Hz are longer at " + std::to_string(rate) + " Hz than the longest sound read");
  const auto out_frames = static_cast<std::size_t>(std::llround(out_length));
  out.samples.assign(out_frames * static_cast<std::size_t>(sound.channels), 0.0f);
  if (out_frames == 0) return out;  // (soxr takes a null output for a flush)
  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
  const soxr_quality_spec_t quality = soxr_quality_spec(SOXR_HQ, 0);
  std::size_t done_in = 0, done_out = 0;
  const soxr_error_t e =
      soxr_oneshot(sound.rate, rate, static_cast<unsigned>(sound.channels), sound.samples.data(), in_frames,
                   &done_in, out.samples.data(), out_frames, &done_out, &io, &quality, nullptr);
  if (e) throw Error(std::string("resample: ") + e);
  out.samples.resize(done_out * static_cast<std::size_t>(sound.channels));
  out.samples.resize(out_frames * static_cast<std::size_t>(sound.channels), 0.0f);
  return out;
}

std::vector<std::uint8_t> wav_bytes(const Sound& sound) {
  const std::uint64_t data = sound.samples.size() * 2;
  if (data > 0xFFFFFFFFu - 36) throw Error("wav: a sound too long for a WAV file (4 GiB)");
  std::vector<std::uint8_t> out;
  out.reserve(44 + data);
  const auto put = [&](std::uint32_t v, int n) {
    for (int i = 0; i < n; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  const auto tag = [&](const char* t) { out.insert(out.end(), t, t + 4); };
  const auto channels = static_cast<std::uint32_t>(sound.channels);
  const auto rate = static_cast<std::uint32_t>(sound.rate);
  tag("RIFF");
  put(static_cast<std::uint32_t>(36 + data), 4);
  tag("WAVE");
  tag("fmt ");
  put(16, 4);
  put(1, 2);  // PCM
  put(channels, 2);
  put(rate, 4);
  put(rate * channels * 2, 4);  // bytes per second
  put(channels * 2, 2);         // block align
  put(16, 2);                   // bits per sample
  tag("data");
  put(static_cast<std::uint32_t>(data), 4);
  for (float v : sound.samples) {
    const long q = std::clamp(std::lround(static_cast<double>(v) * 32768.0), -32768L, 32767L);
    put(static_cast<std::uint32_t>(static_cast<std::uint16_t>(static_cast<std::int16_t>(q))), 2);
  }
  return out;
}

SoundComparison compare_sound(const Sound& reference, const Sound& test, long max_lag) {
  if (reference.rate != test.rate || reference.channels != test.channels)
    throw Error("compare_sound: the sounds differ in rate or channels");
  const auto channels = static_cast<std::size_t>(reference.channels);
  const auto n = static_cast<long>(std::min(reference.frames(), test.frames()));
  const auto ref = [&](long i) {
    return static_cast<double>(reference.samples[static_cast<std::size_t>(i) * channels]);
  };
  const auto tst = [&](long i) {
    return static_cast<double>(test.samples[static_cast<std::size_t>(i) * channels]);
  };
  SoundComparison c;
  double best = -1e300;
  for (long lag = -max_lag; lag <= max_lag; ++lag) {
    double dot = 0.0;
    for (long i = std::max(0L, -lag); i < n && i + lag < n; ++i) dot += ref(i) * tst(i + lag);
    if (dot > best) {
      best = dot;
      c.lag = lag;
    }
  }
  double power_ref = 0.0, power_test = 0.0, power_diff = 0.0;
  for (long i = std::max(0L, -c.lag); i < n && i + c.lag < n; ++i) {
    const double a = ref(i), b = tst(i + c.lag);
    power_ref += a * a;
    power_test += b * b;
    power_diff += (a - b) * (a - b);
    ++c.samples;
  }
  c.level_db = 10.0 * std::log10(std::max(power_test, 1e-300) / std::max(power_ref, 1e-300));
  c.snr_db = 10.0 * std::log10(std::max(power_ref, 1e-300) / std::max(power_diff, 1e-300));
  return c;
}

}  // namespace tempomesh
