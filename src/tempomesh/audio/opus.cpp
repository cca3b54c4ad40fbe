#include "tempomesh/audio/opus.h"

#include "tempomesh/core/error.h"

#include <opus.h>

#include <algorithm>

namespace tempomesh {

int default_sound_kbps(int channels) { return channels >= 2 ? 80 : 48; }

struct SoundEncoder::Impl {
  const Sound& sound;
  int channels = 0, kbps = 0;
  OpusEncoder* encoder = nullptr;
  std::uint32_t lookahead = 0;
  ~Impl() {
    if (encoder) opus_encoder_destroy(encoder);
  }
};

SoundEncoder::SoundEncoder(const Sound& sound, const SoundEncoderOptions& options) : impl_(new Impl{sound}) {
  if (sound.rate != kSoundRate) throw Error("sound encoder: the sound must be at 48000 Hz");
  if (sound.channels < 1 || sound.channels > kMaxSoundChannels)
    throw Error("sound encoder: " + std::to_string(sound.channels) +
                " channels (a sound track is mono or stereo: mix it down first)");
  const int kbps = options.bitrate_kbps > 0 ? options.bitrate_kbps : default_sound_kbps(sound.channels);
  if (kbps < kMinSoundKbps || kbps > kMaxSoundKbps)
    throw Error("sound encoder: a rate of " + std::to_string(kbps) + " kbit/s (" +
                std::to_string(kMinSoundKbps) + ".." + std::to_string(kMaxSoundKbps) + ")");
  impl_->channels = sound.channels;
  impl_->kbps = kbps;
  int error = OPUS_OK;
  impl_->encoder = opus_encoder_create(kSoundRate, sound.channels, OPUS_APPLICATION_AUDIO, &error);
  if (error != OPUS_OK || !impl_->encoder) throw Error(std::string("sound encoder: ") + opus_strerror(error));
  opus_encoder_ctl(impl_->encoder, OPUS_SET_BITRATE(kbps * 1000));
  opus_encoder_ctl(impl_->encoder, OPUS_SET_VBR(1));
  opus_encoder_ctl(impl_->encoder, OPUS_SET_VBR_CONSTRAINT(1));  // a streaming rate: close to the target
  opus_encoder_ctl(impl_->encoder, OPUS_SET_COMPLEXITY(std::clamp(options.complexity, 0, 10)));
  opus_int32 lookahead = 0;
  opus_encoder_ctl(impl_->encoder, OPUS_GET_LOOKAHEAD(&lookahead));
  impl_->lookahead = static_cast<std::uint32_t>(std::max(0, lookahead));
}

SoundEncoder::~SoundEncoder() = default;
int SoundEncoder::bitrate_kbps() const { return impl_->kbps; }
int SoundEncoder::channels() const { return impl_->channels; }

SegmentSound SoundEncoder::encode(std::int64_t first, std::uint32_t count, std::uint64_t first_sample) {
  Impl& m = *impl_;
  opus_encoder_ctl(m.encoder, OPUS_RESET_STATE);  // each segment on its own, as a fresh encoder
  SegmentSound out;
  out.codec = kSoundCodecOpus;
  out.channels = m.channels;
  out.rate = kSoundRate;
  out.first_sample = first_sample;
  out.samples = count;
  // Decoded sample j is input sample j - lookahead of what the encoder was fed, from `start` on.
  out.skip = m.lookahead + kSoundPreRoll;
  const std::int64_t start = first - kSoundPreRoll;
  const std::uint64_t total = std::uint64_t{out.skip} + count;
  const std::uint64_t packets = (total + kSoundPacketSamples - 1) / kSoundPacketSamples;
  const auto channels = static_cast<std::size_t>(m.channels);
  const auto frames = static_cast<std::int64_t>(m.sound.frames());
  std::vector<float> pcm(kSoundPacketSamples * channels);
  std::vector<unsigned char> packet(4000);
  out.packets.reserve(packets);
  for (std::uint64_t k = 0; k < packets; ++k) {
    const std::int64_t at = start + static_cast<std::int64_t>(k * kSoundPacketSamples);
    for (std::uint32_t i = 0; i < kSoundPacketSamples; ++i) {
      const std::int64_t s = at + i;
      for (std::size_t c = 0; c < channels; ++c)
        pcm[i * channels + c] =
            s >= 0 && s < frames ? m.sound.samples[static_cast<std::size_t>(s) * channels + c] : 0.0f;
    }
    const opus_int32 n = opus_encode_float(m.encoder, pcm.data(), static_cast<int>(kSoundPacketSamples),
                                           packet.data(), static_cast<opus_int32>(packet.size()));
    if (n < 0) throw Error(std::string("sound encoder: ") + opus_strerror(n));
    out.packets.emplace_back(packet.begin(), packet.begin() + n);
  }
  return out;
}

std::vector<float> decode_segment_sound(const SegmentSound& sound, const std::string& what) {
  if (sound.codec != kSoundCodecOpus) throw DecodeError(what + ": not Opus");
  if (sound.channels < 1 || sound.channels > kMaxSoundChannels || sound.rate != kSoundRate)
    throw DecodeError(what + ": " + std::to_string(sound.channels) + " channels at " +
                      std::to_string(sound.rate) + " Hz");
  int error = OPUS_OK;
  OpusDecoder* decoder = opus_decoder_create(kSoundRate, sound.channels, &error);
  if (error != OPUS_OK || !decoder) throw DecodeError(what + ": " + opus_strerror(error));
  const std::unique_ptr<OpusDecoder, void (*)(OpusDecoder*)> owner(decoder, opus_decoder_destroy);
  const auto channels = static_cast<std::size_t>(sound.channels);
  const std::uint64_t wanted = std::uint64_t{sound.skip} + sound.samples;
  std::vector<float> out;
  out.reserve(static_cast<std::size_t>(wanted + kSoundPacketSamples) * channels);
  std::vector<float> pcm(kMaxSoundPacketSamples * channels);
  for (std::size_t k = 0; k < sound.packets.size() && out.size() < wanted * channels; ++k) {
    const auto& p = sound.packets[k];
    const int n =
        opus_decode_float(decoder, p.data(), static_cast<opus_int32>(p.size()), pcm.data(), 5760, 0);
    if (n < 0) throw DecodeError(what + ": packet " + std::to_string(k) + ": " + opus_strerror(n));
    out.insert(out.end(), pcm.begin(),
               pcm.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(n) * channels));
  }
  if (out.size() < wanted * channels)
    throw DecodeError(what + ": its packets decode to " + std::to_string(out.size() / channels) +
                      " samples, " + std::to_string(wanted) + " needed");
  out.erase(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(std::size_t{sound.skip} * channels));
  out.resize(std::size_t{sound.samples} * channels);
  return out;
}

}  // namespace tempomesh
