// The texture track's video coding: RGB atlases to AV1 (libaom encodes, dav1d
// decodes) or VP9 (libvpx both ways) and back, one closed group of pictures
// per key-frame group so that every group decodes on its own. The packets are
// what WebCodecs' VideoDecoder takes (AV1: one temporal unit of OBUs, low
// overhead format; VP9: one frame or superframe), one per shown frame.
#pragma once

#include "tempomesh/codec/texture_codec.h"
#include "tempomesh/core/image.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tempomesh {

/// A video codec of the texture track; the values are the format's codec ids (codec/texture_codec.h).
enum class VideoCodec : std::uint8_t { av1 = kTextureCodecAv1, vp9 = kTextureCodecVp9 };

/// "av1" or "vp9".
std::string_view video_codec_name(VideoCodec codec);
/// The codec named `name` ("av1", "vp9"), or nothing.
std::optional<VideoCodec> parse_video_codec(std::string_view name);
/// The codec with format id `id`, or nothing.
std::optional<VideoCodec> video_codec_from_id(std::uint32_t id);
/// The WebCodecs codec string of a stream of this codec and size (for a player).
std::string webcodecs_codec_string(VideoCodec codec, int width, int height);
/// The AV1 codec configuration record (av1C, as Matroska's and MP4's AV1 mappings carry it) of
/// the texture track's AV1 at this size: profile 0, the level of `webcodecs_codec_string`, main
/// tier, 8-bit 4:2:0; no configuration OBUs (each key frame's unit carries its sequence header).
std::vector<std::uint8_t> av1_codec_configuration(int width, int height);

/// Picture sizes the texture track takes (each side, texels; even).
inline constexpr int kMinVideoSide = 16, kMaxVideoSide = 8192;
/// Rates the texture track takes, kbit/s (`VideoEncoderOptions::bitrate_kbps`; the one range,
/// the run's option checks it too: pipeline/options.h).
inline constexpr int kMinVideoKbps = 1, kMaxVideoKbps = 1000000;
/// Encoder speeds the options take (-1: the codec's default).
inline constexpr int kMaxVideoSpeed = 10;

/// Options for `VideoTrackEncoder`.
struct VideoEncoderOptions {
  VideoCodec codec = VideoCodec::av1;
  int width = 0, height = 0;  ///< Picture size; even, kMinVideoSide .. kMaxVideoSide.
  double fps = 30.0;
  /// Target bit rate of the track, kbit/s, on average over the track (TextureRateControl).
  int bitrate_kbps = 2000;
  /// A fixed quantizer for every group (0..kMaxQuantizer) instead of a bit rate; -1: off.
  int quantizer = -1;
  /// Encoder speed (the libraries' real-time cpu-used; lower is slower and
  /// better): AV1 5..10, VP9 5..9, others clamped. -1: AV1 8, VP9 7.
  int speed = -1;
  int threads = 0;  ///< Encoder threads; 0: the pool's size (core/parallel.h).
};

/// Quantizers of the texture track: 0 (finest) .. 63 (coarsest), the
/// libraries' common scale (libaom and libvpx alike).
inline constexpr int kMaxQuantizer = 63;

/// Encodes one key-frame group as one closed group of pictures at one
/// quantizer: the first picture a key frame, one packet per picture (no
/// look-ahead), no reference outside the group, so that the group decodes on
/// its own. Throws Error on a bad size or options, or when the codec library
/// refuses the configuration.
std::vector<std::vector<std::uint8_t>> encode_group(const std::vector<Image>& pictures,
                                                    const VideoEncoderOptions& options, int quantizer);

/// The texture track's rate control, group by group: each group is coded at
/// one quantizer, chosen from the last group's size (log2 of the size falls
/// linearly with the quantizer) so that the track keeps to
/// `VideoEncoderOptions::bitrate_kbps` on average, what earlier groups over-
/// or underspent paid back over the next few; a group more than 1.5x off its
/// budget is coded once more. With `VideoEncoderOptions::quantizer` >= 0 every
/// group takes that quantizer (constant quality).
class TextureRateControl {
 public:
  explicit TextureRateControl(const VideoEncoderOptions& options);
  /// Codes the next group; `quantizer` receives the one used.
  std::vector<std::vector<std::uint8_t>> encode(const std::vector<Image>& pictures, int* quantizer = nullptr);
  /// Groups coded twice so far.
  [[nodiscard]] std::size_t retries() const { return retries_; }

 private:
  [[nodiscard]] double budget_bits(std::size_t frames) const;
  [[nodiscard]] int quantizer_for(std::size_t frames) const;
  void update(int quantizer, std::size_t frames, std::size_t bytes);

  VideoEncoderOptions o_;
  int q_ = 0, last_q_ = 0;
  double last_bits_ = 0.0, debt_bits_ = 0.0;
  std::size_t last_frames_ = 1, retries_ = 0;
  bool have_model_ = false;
};

/// A whole track through `TextureRateControl`: groups start at `group_starts` (increasing, the first 0).
std::vector<std::vector<std::uint8_t>> encode_track(const std::vector<Image>& pictures,
                                                    const std::vector<std::size_t>& group_starts,
                                                    const VideoEncoderOptions& options);

/// Decodes one group's packets in order (the first must be a key frame):
/// one RGB picture per packet. Throws DecodeError on damaged data or a picture
/// of another size than expected.
class VideoGroupDecoder {
 public:
  /// `threads`: 0 takes the pool's size.
  VideoGroupDecoder(VideoCodec codec, int width, int height, int threads = 0);
  ~VideoGroupDecoder();
  VideoGroupDecoder(const VideoGroupDecoder&) = delete;
  VideoGroupDecoder& operator=(const VideoGroupDecoder&) = delete;

  /// The picture of the next packet.
  Image decode(const std::uint8_t* data, std::size_t size);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The 4:2:0 picture the codecs code (BT.709, studio range: Y 16..235, Cb/Cr
/// 16..240; chroma the mean of each 2x2 block) and back; exposed for tests.
struct Yuv420 {
  int width = 0, height = 0;
  std::vector<std::uint8_t> y, u, v;  ///< width x height; (width/2) x (height/2) each.
};
Yuv420 rgb_to_yuv420(const Image& rgb);
Image yuv420_to_rgb(const Yuv420& yuv);

}  // namespace tempomesh
