// The texture track's video coding: colour conversion, AV1 and VP9 round
// trips, one packet per picture, groups that decode on their own, damage.
#include "tempomesh/video/video.h"
#include "tempomesh/core/error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tempomesh {
namespace {

/// A smooth moving pattern (what a re-baked atlas is like): frame t shifts it.
Image pattern(int w, int h, int t) {
  Image im(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double s = 0.05 * (x + 2 * t), r = 0.07 * y;
      im.set(x, y,
             {static_cast<std::uint8_t>(128 + 100 * std::sin(s)),
              static_cast<std::uint8_t>(128 + 90 * std::cos(r)),
              static_cast<std::uint8_t>(128 + 80 * std::sin(s + r))});
    }
  return im;
}

double psnr(const Image& a, const Image& b) {
  double se = 0.0;
  for (std::size_t i = 0; i < a.rgb.size(); ++i) {
    const double d = static_cast<double>(a.rgb[i]) - b.rgb[i];
    se += d * d;
  }
  const double mse = se / static_cast<double>(a.rgb.size());
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

TEST(Video, Yuv420RoundTripOfASmoothImage) {
  const Image in = pattern(64, 48, 0);
  const Yuv420 yuv = rgb_to_yuv420(in);
  ASSERT_EQ(yuv.y.size(), 64u * 48u);
  ASSERT_EQ(yuv.u.size(), 32u * 24u);
  // Studio range: white is Y 235, neutral chroma 128; black Y 16.
  Image white(16, 16), black(16, 16);
  std::fill(white.rgb.begin(), white.rgb.end(), 255);
  const Yuv420 w = rgb_to_yuv420(white), k = rgb_to_yuv420(black);
  EXPECT_EQ(w.y[0], 235);
  EXPECT_EQ(w.u[0], 128);
  EXPECT_EQ(w.v[0], 128);
  EXPECT_EQ(k.y[0], 16);
  // Smooth colour survives 4:2:0 within the rounding of studio range.
  EXPECT_GT(psnr(in, yuv420_to_rgb(yuv)), 38.0);
  // Pure red: BT.709 gives Y = 16 + 219 * 0.2126, Cr = 240.
  Image red(16, 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) red.set(x, y, {255, 0, 0});
  const Yuv420 r = rgb_to_yuv420(red);
  EXPECT_EQ(r.y[0], static_cast<int>(std::lround(16 + 219 * 0.2126)));
  EXPECT_EQ(r.v[0], 240);
  const Image back = yuv420_to_rgb(r);
  EXPECT_NEAR(back.at(5, 5)[0], 255, 2);
  EXPECT_NEAR(back.at(5, 5)[1], 0, 2);
}

TEST(Video, RefusesOddAndTinyPictures) {
  EXPECT_THROW(rgb_to_yuv420(Image(17, 16)), Error);
  EXPECT_THROW(rgb_to_yuv420(Image(8, 8)), Error);
  VideoEncoderOptions o;
  o.width = 64;
  o.height = 63;
  EXPECT_THROW(encode_group({}, o, 30), Error);
  o.height = 64;
  o.bitrate_kbps = 0;
  EXPECT_THROW(TextureRateControl{o}, Error);
  o.bitrate_kbps = 100;
  EXPECT_THROW(encode_group({}, o, 64), Error);
  EXPECT_THROW(encode_group({Image(32, 64)}, o, 30), Error);
  EXPECT_THROW(VideoGroupDecoder(VideoCodec::av1, 15, 64), DecodeError);
}

TEST(Video, CodecNamesAndWebCodecsStrings) {
  EXPECT_EQ(parse_video_codec("av1"), VideoCodec::av1);
  EXPECT_EQ(parse_video_codec("vp9"), VideoCodec::vp9);
  EXPECT_FALSE(parse_video_codec("h264"));
  EXPECT_EQ(video_codec_from_id(2), VideoCodec::vp9);
  EXPECT_FALSE(video_codec_from_id(0));
  EXPECT_EQ(webcodecs_codec_string(VideoCodec::av1, 1024, 1024), "av01.0.05M.08");
  EXPECT_EQ(webcodecs_codec_string(VideoCodec::av1, 2048, 1024), "av01.0.08M.08");
  EXPECT_EQ(webcodecs_codec_string(VideoCodec::vp9, 1024, 1024), "vp09.00.40.08");
  EXPECT_EQ(webcodecs_codec_string(VideoCodec::vp9, 512, 512), "vp09.00.30.08");
}

class VideoCodecs : public ::testing::TestWithParam<VideoCodec> {};

TEST_P(VideoCodecs, GroupRoundTripOnePacketPerPictureAndGroupsDecodeAlone) {
  const int w = 128, h = 96, n = 6;
  VideoEncoderOptions o;
  o.codec = GetParam();
  o.width = w;
  o.height = h;
  o.bitrate_kbps = 1500;
  o.speed = 9;
  // Two groups of one track: frames 0..n-1 and n..2n-1 (a jump between them).
  std::vector<Image> all, a, b;
  for (int t = 0; t < n; ++t) a.push_back(pattern(w, h, t));
  for (int t = 0; t < n; ++t) b.push_back(pattern(w, h, 40 + t));
  all = a;
  all.insert(all.end(), b.begin(), b.end());
  const auto packets = encode_track(all, {0, static_cast<std::size_t>(n)}, o);
  ASSERT_EQ(packets.size(), static_cast<std::size_t>(2 * n));
  const std::vector<std::vector<std::uint8_t>> pa(packets.begin(), packets.begin() + n),
      pb(packets.begin() + n, packets.end());
  std::size_t bytes = 0;
  for (const auto& p : pa) bytes += p.size();
  EXPECT_GT(bytes, 100u);
  // The second group decodes alone (its first packet is a key frame), and
  // after the first group in a fresh decoder equally.
  VideoGroupDecoder alone(o.codec, w, h);
  for (int t = 0; t < n; ++t) {
    const Image d = alone.decode(pb[t].data(), pb[t].size());
    ASSERT_EQ(d.width, w);
    ASSERT_EQ(d.height, h);
    EXPECT_GT(psnr(b[t], d), 30.0) << "picture " << t;
  }
  VideoGroupDecoder first(o.codec, w, h);
  for (int t = 0; t < n; ++t) EXPECT_GT(psnr(a[t], first.decode(pa[t].data(), pa[t].size())), 30.0);
}

TEST_P(VideoCodecs, DamageAndWrongSizesAreDecodeErrors) {
  const int w = 64, h = 64;
  VideoEncoderOptions o;
  o.codec = GetParam();
  o.width = w;
  o.height = h;
  o.speed = 9;
  const auto p = encode_track({pattern(w, h, 0), pattern(w, h, 1)}, {0}, o);
  ASSERT_EQ(p.size(), 2u);
  {  // a track that claims another size
    VideoGroupDecoder d(o.codec, 2 * w, h);
    EXPECT_THROW(d.decode(p[0].data(), p[0].size()), DecodeError);
  }
  {  // an inter frame with no key frame before it
    VideoGroupDecoder d(o.codec, w, h);
    EXPECT_THROW(d.decode(p[1].data(), p[1].size()), DecodeError);
  }
  {  // garbage and empty packets
    VideoGroupDecoder d(o.codec, w, h);
    const std::vector<std::uint8_t> junk(200, 0xA5);
    EXPECT_THROW(d.decode(junk.data(), junk.size()), DecodeError);
    EXPECT_THROW(d.decode(junk.data(), 0), DecodeError);
  }
  {  // a cut key frame
    VideoGroupDecoder d(o.codec, w, h);
    EXPECT_THROW(d.decode(p[0].data(), p[0].size() / 3), DecodeError);
  }
}

INSTANTIATE_TEST_SUITE_P(Codecs, VideoCodecs, ::testing::Values(VideoCodec::av1, VideoCodec::vp9),
                         [](const auto& p) { return std::string(video_codec_name(p.param)); });

}  // namespace
}  // namespace tempomesh
