#include "tempomesh/pipeline/webm_export.h"

#include "tempomesh/audio/opus.h"
#include "tempomesh/core/error.h"
#include "tempomesh/io/webm.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>

#include <cmath>

namespace tempomesh {

WebmExport webm_of(FrameSource& source, std::size_t first, std::size_t last) {
  const SourceInfo& in = source.info();
  if (!in.texture && in.sound.codec == 0)
    throw Error(fmt::format("{}: no texture track and no sound track to write as WebM", in.name));
  WebmExport out;
  last = std::min(last, in.frames - 1);
  const std::vector<const FrameGroup*> groups = source.groups(first, last);
  if (groups.empty()) throw Error(fmt::format("{}: no frame in {}-{}", in.name, first, last));
  out.first_frame = groups.front()->first_frame;
  out.frames = groups.back()->first_frame + groups.back()->frames - out.first_frame;
  const auto ns = [&](double seconds) { return static_cast<std::uint64_t>(std::llround(seconds * 1e9)); };
  std::optional<WebmTrack> video, sound;
  std::vector<WebmBlock> video_blocks, sound_blocks;
  if (in.texture) {
    const auto codec = video_codec_from_id(in.texture_codec);
    if (!codec) throw DecodeError(fmt::format("{}: unknown texture codec {}", in.name, in.texture_codec));
    video = WebmTrack{};
    video->codec_id = *codec == VideoCodec::av1 ? "V_AV1" : "V_VP9";
    if (*codec == VideoCodec::av1)
      video->codec_private = av1_codec_configuration(in.texture_width, in.texture_height);
    video->width = in.texture_width;
    video->height = in.texture_height;
    for (const FrameGroup* g : groups) {
      SegmentTexture t = source.texture_block(g->index);
      for (std::size_t k = 0; k < t.packets.size(); ++k)
        video_blocks.push_back({ns(static_cast<double>(g->first_frame + k - out.first_frame) / in.fps),
                                k == 0, std::move(t.packets[k])});
    }
    out.video = true;
  }
  if (in.sound.codec != 0) {
    const SourceSound s = source.sound(out.first_frame, out.first_frame + out.frames - 1);
    SoundEncoderOptions o;
    o.bitrate_kbps = std::min(kMaxSoundKbps, 2 * default_sound_kbps(in.sound.channels));
    SoundEncoder encoder(s.sound, o);
    const SegmentSound coded = encoder.encode(0, static_cast<std::uint32_t>(s.sound.frames()), 0);
    sound = WebmTrack{};
    sound->codec_id = "A_OPUS";
    sound->channels = in.sound.channels;
    sound->codec_private = opus_head(in.sound.channels, static_cast<std::uint16_t>(coded.skip));
    sound->codec_delay_ns = ns(static_cast<double>(coded.skip) / kSoundRate);
    sound->seek_preroll_ns = 80000000;  // RFC 7845's 80 ms
    for (std::size_t k = 0; k < coded.packets.size(); ++k)
      sound_blocks.push_back(
          {ns(static_cast<double>(k * kSoundPacketSamples) / kSoundRate), true, coded.packets[k]});
    out.sound = true;
    out.sound_kbps = encoder.bitrate_kbps();
  }
  out.bytes = webm_bytes(video, video_blocks, sound, sound_blocks, static_cast<double>(out.frames) / in.fps);
  return out;
}

}  // namespace tempomesh
