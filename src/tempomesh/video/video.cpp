#include "tempomesh/video/video.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/parallel.h"

#include <aom/aom_encoder.h>
#include <aom/aomcx.h>
#include <dav1d/dav1d.h>
#include <fmt/format.h>
#include <vpx/vp8cx.h>
#include <vpx/vp8dx.h>
#include <vpx/vpx_decoder.h>
#include <vpx/vpx_encoder.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace tempomesh {

std::string_view video_codec_name(VideoCodec codec) {
  return texture_codec_name(static_cast<std::uint32_t>(codec));
}

std::optional<VideoCodec> parse_video_codec(std::string_view name) {
  return video_codec_from_id(texture_codec_id(name));
}

std::optional<VideoCodec> video_codec_from_id(std::uint32_t id) {
  if (texture_codec_name(id).empty()) return std::nullopt;
  return static_cast<VideoCodec>(id);
}

namespace {

/// The first level of `levels` (largest picture area, level; increasing) that
/// holds `area`; the last one beyond them all.
template <std::size_t N>
int level_for(double area, const std::pair<double, int> (&levels)[N]) {
  for (const auto& [max_area, level] : levels)
    if (area <= max_area) return level;
  return levels[N - 1].second;
}

}  // namespace

std::string webcodecs_codec_string(VideoCodec codec, int width, int height) {
  // The level from the picture size alone (the track's rates are far below every level's limit).
  const double area = static_cast<double>(width) * height;
  if (codec == VideoCodec::av1) {
    // AV1 Annex A: seq_level_idx 0 (2.0), 1 (2.1), 4 (3.0), 5 (3.1), 8 (4.0), 12 (5.0), 16 (6.0).
    static constexpr std::pair<double, int> kLevels[] = {
        {147456, 0}, {278784, 1}, {665856, 4}, {1065024, 5}, {2359296, 8}, {8912896, 12}, {35651584, 16}};
    return fmt::format("av01.0.{:02d}M.08", level_for(area, kLevels));
  }
  // VP9 levels 1 .. 6 by picture size (the WebM project's level table).
  static constexpr std::pair<double, int> kLevels[] = {{36864, 10},   {73728, 11},   {122880, 20},
                                                       {245760, 21},  {552960, 30},  {983040, 31},
                                                       {2228224, 40}, {8912896, 50}, {35651584, 60}};
  return fmt::format("vp09.00.{:02d}.08", level_for(area, kLevels));
}

std::vector<std::uint8_t> av1_codec_configuration(int width, int height) {
  // "av01.0.LLM.08": the level from the string, the rest what the encoder writes.
  const std::string codec = webcodecs_codec_string(VideoCodec::av1, width, height);
  const int level = std::stoi(codec.substr(7, 2));
  return {0x81,                                     // marker 1, version 1
          static_cast<std::uint8_t>(level & 0x1F),  // seq_profile 0, seq_level_idx_0
          0x0C,   // main tier, 8 bits, not monochrome, chroma subsampled in x and y, position unknown
          0x00};  // no initial presentation delay
}

// --- colour ---------------------------------------------------------------

namespace {

// BT.709 luma weights; Pb = (B - Y) / 1.8556, Pr = (R - Y) / 1.5748.
constexpr double kR = 0.2126, kG = 0.7152, kB = 0.0722, kCb = 1.8556, kCr = 1.5748;

std::uint8_t clamp8(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

bool valid_size(int width, int height) {
  return width >= kMinVideoSide && height >= kMinVideoSide && width <= kMaxVideoSide &&
         height <= kMaxVideoSide && width % 2 == 0 && height % 2 == 0;
}

void check_size(int width, int height, const char* what) {
  if (!valid_size(width, height))
    throw Error(fmt::format("{}: a texture video picture of {}x{} texels; each side must be even and {}..{}",
                            what, width, height, kMinVideoSide, kMaxVideoSide));
}

/// RGB from studio-range 4:2:0 planes, chroma upsampled bilinearly (samples at the centre of each 2x2 block).
Image planes_to_rgb(int width, int height, const std::uint8_t* y, std::ptrdiff_t y_stride,
                    const std::uint8_t* u, const std::uint8_t* v, std::ptrdiff_t uv_stride) {
  Image out(width, height);
  const int cw = width / 2, ch = height / 2;
  parallel_for(static_cast<std::size_t>(height), [&](std::size_t b, std::size_t e) {
    for (std::size_t yy = b; yy < e; ++yy) {
      const int row = static_cast<int>(yy);
      const double cy = std::clamp(row * 0.5 - 0.25, 0.0, ch - 1.0);
      const int y0 = static_cast<int>(cy), y1 = std::min(y0 + 1, ch - 1);
      const double fy = cy - y0;
      for (int x = 0; x < width; ++x) {
        const double cx = std::clamp(x * 0.5 - 0.25, 0.0, cw - 1.0);
        const int x0 = static_cast<int>(cx), x1 = std::min(x0 + 1, cw - 1);
        const double fx = cx - x0;
        auto chroma = [&](const std::uint8_t* p) {
          const double a = p[y0 * uv_stride + x0], bb = p[y0 * uv_stride + x1];
          const double c = p[y1 * uv_stride + x0], d = p[y1 * uv_stride + x1];
          return (a * (1 - fx) + bb * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy;
        };
        const double luma = (y[row * y_stride + x] - 16.0) / 219.0;
        const double pb = (chroma(u) - 128.0) / 224.0, pr = (chroma(v) - 128.0) / 224.0;
        const double r = luma + kCr * pr, bl = luma + kCb * pb;
        const double g = (luma - kR * r - kB * bl) / kG;
        out.set(x, row, {clamp8(255.0 * r), clamp8(255.0 * g), clamp8(255.0 * bl)});
      }
    }
  });
  return out;
}

}  // namespace

Yuv420 rgb_to_yuv420(const Image& rgb) {
  check_size(rgb.width, rgb.height, "video");
  Yuv420 out;
  out.width = rgb.width;
  out.height = rgb.height;
  const int cw = rgb.width / 2, ch = rgb.height / 2;
  out.y.resize(static_cast<std::size_t>(rgb.width) * static_cast<std::size_t>(rgb.height));
  out.u.resize(static_cast<std::size_t>(cw) * static_cast<std::size_t>(ch));
  out.v.resize(out.u.size());
  parallel_for(static_cast<std::size_t>(ch), [&](std::size_t b, std::size_t e) {
    for (std::size_t cyy = b; cyy < e; ++cyy) {
      const int cy = static_cast<int>(cyy);
      for (int cx = 0; cx < cw; ++cx) {
        double pb = 0.0, pr = 0.0;
        for (int k = 0; k < 4; ++k) {
          const int x = 2 * cx + (k & 1), y = 2 * cy + (k >> 1);
          const Rgb c = rgb.at(x, y);
          const double r = c[0] / 255.0, g = c[1] / 255.0, bl = c[2] / 255.0;
          const double luma = kR * r + kG * g + kB * bl;
          out.y[static_cast<std::size_t>(y) * static_cast<std::size_t>(rgb.width) +
                static_cast<std::size_t>(x)] = clamp8(16.0 + 219.0 * luma);
          pb += (bl - luma) / kCb;
          pr += (r - luma) / kCr;
        }
        const std::size_t o =
            static_cast<std::size_t>(cy) * static_cast<std::size_t>(cw) + static_cast<std::size_t>(cx);
        out.u[o] = clamp8(128.0 + 224.0 * pb / 4.0);
        out.v[o] = clamp8(128.0 + 224.0 * pr / 4.0);
      }
    }
  });
  return out;
}

Image yuv420_to_rgb(const Yuv420& yuv) {
  check_size(yuv.width, yuv.height, "video");
  return planes_to_rgb(yuv.width, yuv.height, yuv.y.data(), yuv.width, yuv.u.data(), yuv.v.data(),
                       yuv.width / 2);
}

// --- encoder --------------------------------------------------------------

namespace {

/// The timebase both encoders use: 1/1000 s.
constexpr int kTimebase = 1000;

/// One codec library's encoder, kept for the whole track: one picture in, one
/// packet out (no look-ahead), a key frame on request.
class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::vector<std::uint8_t> encode(const Yuv420& picture, bool key) = 0;
};

class Av1Backend final : public Backend {
 public:
  Av1Backend(const VideoEncoderOptions& o, int quantizer) {
    aom_codec_iface_t* iface = aom_codec_av1_cx();
    aom_codec_enc_cfg_t cfg;
    if (aom_codec_enc_config_default(iface, &cfg, AOM_USAGE_REALTIME) != AOM_CODEC_OK)
      throw Error("texture video: libaom has no default configuration");
    const int threads = o.threads > 0 ? o.threads : static_cast<int>(thread_count());
    cfg.g_w = static_cast<unsigned>(o.width);
    cfg.g_h = static_cast<unsigned>(o.height);
    cfg.g_timebase = {1, kTimebase};
    cfg.g_threads = static_cast<unsigned>(threads);
    cfg.g_pass = AOM_RC_ONE_PASS;
    cfg.g_lag_in_frames = 0;  // a packet per picture: a group is complete when its last picture is in
    // One quantizer for the whole group (the rate is controlled group by group, TextureRateControl).
    cfg.rc_end_usage = AOM_VBR;
    cfg.rc_target_bitrate = 100000;
    cfg.rc_min_quantizer = cfg.rc_max_quantizer = static_cast<unsigned>(quantizer);
    cfg.kf_mode = AOM_KF_DISABLED;  // key frames where the groups start, requested per picture
    if (aom_codec_enc_init(&ctx_, iface, &cfg, 0) != AOM_CODEC_OK)
      throw Error(
          fmt::format("texture video: libaom refuses the configuration ({})", aom_codec_error(&ctx_)));
    width_ = cfg.g_w;
    height_ = cfg.g_h;
    duration_ = std::max<aom_codec_pts_t>(1, std::lround(kTimebase / o.fps));
    aom_codec_control(&ctx_, AOME_SET_CPUUSED, o.speed >= 0 ? std::clamp(o.speed, 5, 10) : 8);
    aom_codec_control(&ctx_, AV1E_SET_ROW_MT, 1u);
    aom_codec_control(&ctx_, AV1E_SET_TILE_COLUMNS, threads > 1 ? 1 : 0);
    aom_codec_control(&ctx_, AV1E_SET_COLOR_PRIMARIES, static_cast<int>(AOM_CICP_CP_BT_709));
    aom_codec_control(&ctx_, AV1E_SET_TRANSFER_CHARACTERISTICS, static_cast<int>(AOM_CICP_TC_BT_709));
    aom_codec_control(&ctx_, AV1E_SET_MATRIX_COEFFICIENTS, static_cast<int>(AOM_CICP_MC_BT_709));
    aom_codec_control(&ctx_, AV1E_SET_COLOR_RANGE, static_cast<int>(AOM_CR_STUDIO_RANGE));
  }
  ~Av1Backend() override { aom_codec_destroy(&ctx_); }
  Av1Backend(const Av1Backend&) = delete;
  Av1Backend& operator=(const Av1Backend&) = delete;

  std::vector<std::uint8_t> encode(const Yuv420& p, bool key) override {
    aom_image_t img;
    // aom_img_wrap takes one buffer; the planes are set by hand below.
    if (!aom_img_wrap(&img, AOM_IMG_FMT_I420, width_, height_, 1, const_cast<std::uint8_t*>(p.y.data())))
      throw Error("texture video: libaom cannot wrap a picture");
    img.planes[AOM_PLANE_Y] = const_cast<std::uint8_t*>(p.y.data());
    img.planes[AOM_PLANE_U] = const_cast<std::uint8_t*>(p.u.data());
    img.planes[AOM_PLANE_V] = const_cast<std::uint8_t*>(p.v.data());
    img.stride[AOM_PLANE_Y] = p.width;
    img.stride[AOM_PLANE_U] = img.stride[AOM_PLANE_V] = p.width / 2;
    img.range = AOM_CR_STUDIO_RANGE;
    img.cp = AOM_CICP_CP_BT_709;
    img.tc = AOM_CICP_TC_BT_709;
    img.mc = AOM_CICP_MC_BT_709;
    if (aom_codec_encode(&ctx_, &img, pts_, static_cast<unsigned long>(duration_), 0) != AOM_CODEC_OK)
      throw Error(fmt::format("texture video: libaom: {}", aom_codec_error(&ctx_)));
    pts_ += duration_;
    std::vector<std::uint8_t> out;
    std::size_t packets = 0;
    aom_codec_iter_t it = nullptr;
    while (const aom_codec_cx_pkt_t* pkt = aom_codec_get_cx_data(&ctx_, &it)) {
      if (pkt->kind != AOM_CODEC_CX_FRAME_PKT) continue;
      if (key && !(pkt->data.frame.flags & AOM_FRAME_IS_KEY))
        throw Error("texture video: libaom did not code a requested key frame");
      const auto* b = static_cast<const std::uint8_t*>(pkt->data.frame.buf);
      out.insert(out.end(), b, b + pkt->data.frame.sz);
      ++packets;
    }
    if (packets != 1)
      throw Error(fmt::format("texture video: libaom gave {} packets for a picture", packets));
    return out;
  }

 private:
  aom_codec_ctx_t ctx_{};
  unsigned width_ = 0, height_ = 0;
  aom_codec_pts_t duration_ = 1, pts_ = 0;
};

class Vp9Backend final : public Backend {
 public:
  Vp9Backend(const VideoEncoderOptions& o, int quantizer) {
    vpx_codec_iface_t* iface = vpx_codec_vp9_cx();
    vpx_codec_enc_cfg_t cfg;
    if (vpx_codec_enc_config_default(iface, &cfg, 0) != VPX_CODEC_OK)
      throw Error("texture video: libvpx has no default configuration");
    const int threads = o.threads > 0 ? o.threads : static_cast<int>(thread_count());
    cfg.g_w = static_cast<unsigned>(o.width);
    cfg.g_h = static_cast<unsigned>(o.height);
    cfg.g_timebase = {1, kTimebase};
    cfg.g_threads = static_cast<unsigned>(threads);
    cfg.g_pass = VPX_RC_ONE_PASS;
    cfg.g_lag_in_frames = 0;
    cfg.rc_end_usage = VPX_VBR;
    cfg.rc_target_bitrate = 100000;
    cfg.rc_min_quantizer = cfg.rc_max_quantizer = static_cast<unsigned>(quantizer);
    cfg.kf_mode = VPX_KF_DISABLED;
    if (vpx_codec_enc_init(&ctx_, iface, &cfg, 0) != VPX_CODEC_OK)
      throw Error(
          fmt::format("texture video: libvpx refuses the configuration ({})", vpx_codec_error(&ctx_)));
    width_ = cfg.g_w;
    height_ = cfg.g_h;
    duration_ = std::max<vpx_codec_pts_t>(1, std::lround(kTimebase / o.fps));
    vpx_codec_control(&ctx_, VP8E_SET_CPUUSED, o.speed >= 0 ? std::clamp(o.speed, 5, 9) : 7);
    vpx_codec_control(&ctx_, VP9E_SET_ROW_MT, 1u);
    vpx_codec_control(&ctx_, VP9E_SET_TILE_COLUMNS, threads > 1 ? 1 : 0);
    vpx_codec_control(&ctx_, VP9E_SET_COLOR_SPACE, static_cast<int>(VPX_CS_BT_709));
    vpx_codec_control(&ctx_, VP9E_SET_COLOR_RANGE, static_cast<int>(VPX_CR_STUDIO_RANGE));
  }
  ~Vp9Backend() override { vpx_codec_destroy(&ctx_); }
  Vp9Backend(const Vp9Backend&) = delete;
  Vp9Backend& operator=(const Vp9Backend&) = delete;

  std::vector<std::uint8_t> encode(const Yuv420& p, bool key) override {
    vpx_image_t img;
    if (!vpx_img_wrap(&img, VPX_IMG_FMT_I420, width_, height_, 1, const_cast<std::uint8_t*>(p.y.data())))
      throw Error("texture video: libvpx cannot wrap a picture");
    img.planes[VPX_PLANE_Y] = const_cast<std::uint8_t*>(p.y.data());
    img.planes[VPX_PLANE_U] = const_cast<std::uint8_t*>(p.u.data());
    img.planes[VPX_PLANE_V] = const_cast<std::uint8_t*>(p.v.data());
    img.stride[VPX_PLANE_Y] = p.width;
    img.stride[VPX_PLANE_U] = img.stride[VPX_PLANE_V] = p.width / 2;
    img.cs = VPX_CS_BT_709;
    img.range = VPX_CR_STUDIO_RANGE;
    if (vpx_codec_encode(&ctx_, &img, pts_, static_cast<unsigned long>(duration_), 0, VPX_DL_REALTIME) !=
        VPX_CODEC_OK)
      throw Error(fmt::format("texture video: libvpx: {}", vpx_codec_error(&ctx_)));
    pts_ += duration_;
    std::vector<std::uint8_t> out;
    std::size_t packets = 0;
    vpx_codec_iter_t it = nullptr;
    while (const vpx_codec_cx_pkt_t* pkt = vpx_codec_get_cx_data(&ctx_, &it)) {
      if (pkt->kind != VPX_CODEC_CX_FRAME_PKT) continue;
      if (key && !(pkt->data.frame.flags & VPX_FRAME_IS_KEY))
        throw Error("texture video: libvpx did not code a requested key frame");
      const auto* b = static_cast<const std::uint8_t*>(pkt->data.frame.buf);
      out.insert(out.end(), b, b + pkt->data.frame.sz);
      ++packets;
    }
    if (packets != 1)
      throw Error(fmt::format("texture video: libvpx gave {} packets for a picture", packets));
    return out;
  }

 private:
  vpx_codec_ctx_t ctx_{};
  unsigned width_ = 0, height_ = 0;
  vpx_codec_pts_t duration_ = 1, pts_ = 0;
};

}  // namespace

void check_encoder_options(const VideoEncoderOptions& options) {
  check_size(options.width, options.height, "texture video");
  if (options.bitrate_kbps < kMinVideoKbps || options.bitrate_kbps > kMaxVideoKbps)
    throw Error(fmt::format("texture video: a bit rate of {} kbit/s ({} .. {})", options.bitrate_kbps,
                            kMinVideoKbps, kMaxVideoKbps));
  if (!(options.fps > 0 && options.fps <= 1000))
    throw Error("texture video: the frame rate must be in (0, 1000]");
  if (options.speed < -1 || options.speed > kMaxVideoSpeed)
    throw Error(fmt::format("texture video: the speed must be -1 or 0..{}", kMaxVideoSpeed));
  if (options.quantizer < -1 || options.quantizer > kMaxQuantizer)
    throw Error(fmt::format("texture video: the quantizer must be -1 or 0..{}", kMaxQuantizer));
}

std::vector<std::vector<std::uint8_t>> encode_group(const std::vector<Image>& pictures,
                                                    const VideoEncoderOptions& options, int quantizer) {
  check_encoder_options(options);
  if (quantizer < 0 || quantizer > kMaxQuantizer)
    throw Error(fmt::format("texture video: the quantizer must be 0..{}", kMaxQuantizer));
  std::unique_ptr<Backend> backend;
  if (options.codec == VideoCodec::vp9)
    backend = std::make_unique<Vp9Backend>(options, quantizer);
  else
    backend = std::make_unique<Av1Backend>(options, quantizer);
  std::vector<std::vector<std::uint8_t>> out;
  out.reserve(pictures.size());
  for (std::size_t i = 0; i < pictures.size(); ++i) {
    const Image& p = pictures[i];
    if (p.width != options.width || p.height != options.height)
      throw Error(fmt::format("texture video: a {}x{} picture in a {}x{} track", p.width, p.height,
                              options.width, options.height));
    out.push_back(backend->encode(rgb_to_yuv420(p), i == 0));
  }
  return out;
}

// --- rate control -----------------------------------------------------------

namespace {
/// Bits per texel and picture of a first group, by quantizer, are unknown: a
/// start that suits atlases at 1..8 Mbit/s (Liam at 1024^2 codes 0.2 bit/texel at 40).
constexpr int kFirstQuantizer = 40;
/// Quantizer steps that halve a group's size (measured on Liam for both codecs: 6..9).
constexpr double kStepsPerHalving = 8.0;
}  // namespace

TextureRateControl::TextureRateControl(const VideoEncoderOptions& options) : o_(options) {
  check_encoder_options(options);
  q_ = options.quantizer >= 0 ? options.quantizer : kFirstQuantizer;
}

double TextureRateControl::budget_bits(std::size_t frames) const {
  const double share = 1000.0 * o_.bitrate_kbps * static_cast<double>(frames) / o_.fps;
  // Pay back (or spend) what earlier groups left, over about four groups.
  return std::max(0.25 * share, share - 0.25 * debt_bits_);
}

int TextureRateControl::quantizer_for(std::size_t frames) const {
  if (o_.quantizer >= 0 || !have_model_) return q_;
  // log2(bits) falls linearly with the quantizer: from the last group's point.
  const double want = budget_bits(frames) * static_cast<double>(last_frames_) / static_cast<double>(frames);
  const double q = last_q_ + kStepsPerHalving * std::log2(last_bits_ / want);
  return std::clamp(static_cast<int>(std::lround(q)), 0, kMaxQuantizer);
}

void TextureRateControl::update(int quantizer, std::size_t frames, std::size_t bytes) {
  const double bits = 8.0 * static_cast<double>(bytes);
  debt_bits_ += bits - 1000.0 * o_.bitrate_kbps * static_cast<double>(frames) / o_.fps;
  last_q_ = quantizer;
  last_bits_ = std::max(bits, 1.0);
  last_frames_ = std::max<std::size_t>(frames, 1);
  have_model_ = true;
}

std::vector<std::vector<std::uint8_t>> TextureRateControl::encode(const std::vector<Image>& pictures,
                                                                  int* quantizer) {
  if (pictures.empty()) return {};
  int q = quantizer_for(pictures.size());
  std::vector<std::vector<std::uint8_t>> packets = encode_group(pictures, o_, q);
  auto size = [](const std::vector<std::vector<std::uint8_t>>& p) {
    std::size_t n = 0;
    for (const auto& k : p) n += k.size();
    return n;
  };
  std::size_t bytes = size(packets);
  // A group far off its budget (the first one, a scene that changed) is coded
  // once more at the quantizer the measured size points to.
  const double budget = budget_bits(pictures.size());
  const double ratio = 8.0 * static_cast<double>(bytes) / budget;
  if (o_.quantizer < 0 && (ratio > 1.5 || ratio < 0.5)) {
    const int retry =
        std::clamp(static_cast<int>(std::lround(q + kStepsPerHalving * std::log2(ratio))), 0, kMaxQuantizer);
    if (retry != q) {
      std::vector<std::vector<std::uint8_t>> again = encode_group(pictures, o_, retry);
      const std::size_t again_bytes = size(again);
      // Keep the one nearer the budget (in log terms).
      if (std::abs(std::log2(8.0 * static_cast<double>(again_bytes) / budget)) < std::abs(std::log2(ratio))) {
        packets = std::move(again);
        bytes = again_bytes;
        q = retry;
      }
      ++retries_;
    }
  }
  update(q, pictures.size(), bytes);
  if (quantizer) *quantizer = q;
  return packets;
}

std::vector<std::vector<std::uint8_t>> encode_track(const std::vector<Image>& pictures,
                                                    const std::vector<std::size_t>& group_starts,
                                                    const VideoEncoderOptions& options) {
  TextureRateControl rc(options);
  std::vector<std::vector<std::uint8_t>> out;
  for (std::size_t g = 0; g < group_starts.size(); ++g) {
    const std::size_t a = group_starts[g],
                      b = g + 1 < group_starts.size() ? group_starts[g + 1] : pictures.size();
    if (a >= b || b > pictures.size())
      throw Error("texture video: group starts must increase within the track");
    const std::vector<Image> group(pictures.begin() + static_cast<std::ptrdiff_t>(a),
                                   pictures.begin() + static_cast<std::ptrdiff_t>(b));
    for (auto& p : rc.encode(group)) out.push_back(std::move(p));
  }
  return out;
}

// --- decoder --------------------------------------------------------------

struct VideoGroupDecoder::Impl {
  VideoCodec codec = VideoCodec::av1;
  int width = 0, height = 0;
  std::size_t decoded = 0;
  Dav1dContext* dav1d = nullptr;
  vpx_codec_ctx_t vpx{};
  bool vpx_open = false;

  ~Impl() {
    if (dav1d) dav1d_close(&dav1d);
    if (vpx_open) vpx_codec_destroy(&vpx);
  }

  [[noreturn]] void fail(const std::string& why) const {
    throw DecodeError(
        fmt::format("texture video ({}): picture {}: {}", video_codec_name(codec), decoded, why));
  }

  void check_picture(int w, int h) const {
    if (w != width || h != height) fail(fmt::format("a {}x{} picture in a {}x{} track", w, h, width, height));
  }
};

VideoGroupDecoder::VideoGroupDecoder(VideoCodec codec, int width, int height, int threads)
    : impl_(std::make_unique<Impl>()) {
  impl_->codec = codec;
  impl_->width = width;
  impl_->height = height;
  if (!valid_size(width, height))
    throw DecodeError(fmt::format("texture video: a track of {}x{} texels (each side even, {}..{})", width,
                                  height, kMinVideoSide, kMaxVideoSide));
  const int n = threads > 0 ? threads : static_cast<int>(thread_count());
  if (codec == VideoCodec::av1) {
    Dav1dSettings s;
    dav1d_default_settings(&s);
    s.n_threads = n;
    s.max_frame_delay = 1;  // one picture out per packet in
    s.all_layers = 0;
    s.frame_size_limit = static_cast<unsigned>(width) * static_cast<unsigned>(height);
    s.logger.callback = nullptr;  // damage is reported by the DecodeError, not on stderr
    if (dav1d_open(&impl_->dav1d, &s) != 0) throw DecodeError("texture video: dav1d cannot start");
  } else {
    vpx_codec_dec_cfg_t cfg{};
    cfg.threads = static_cast<unsigned>(n);
    cfg.w = static_cast<unsigned>(width);
    cfg.h = static_cast<unsigned>(height);
    if (vpx_codec_dec_init(&impl_->vpx, vpx_codec_vp9_dx(), &cfg, 0) != VPX_CODEC_OK)
      throw DecodeError("texture video: libvpx cannot start a VP9 decoder");
    impl_->vpx_open = true;
  }
}

VideoGroupDecoder::~VideoGroupDecoder() = default;

Image VideoGroupDecoder::decode(const std::uint8_t* data, std::size_t size) {
  Impl& d = *impl_;
  if (size == 0) d.fail("an empty packet");
  Image out;
  if (d.codec == VideoCodec::av1) {
    Dav1dData in{};
    std::uint8_t* buffer = dav1d_data_create(&in, size);
    if (!buffer) d.fail("out of memory");
    std::memcpy(buffer, data, size);
    Dav1dPicture pic{};
    bool got = false;
    for (int round = 0; round < 64 && !got; ++round) {
      if (in.sz > 0) {
        const int r = dav1d_send_data(d.dav1d, &in);
        if (r < 0 && r != DAV1D_ERR(EAGAIN)) {
          dav1d_data_unref(&in);
          d.fail("damaged data");
        }
      }
      const int g = dav1d_get_picture(d.dav1d, &pic);
      if (g == 0) {
        got = true;
      } else if (g != DAV1D_ERR(EAGAIN)) {
        dav1d_data_unref(&in);
        d.fail("damaged data");
      } else if (in.sz == 0) {
        break;  // all data taken, no picture: the packet held no shown frame
      }
    }
    if (in.sz > 0) dav1d_data_unref(&in);
    if (!got) d.fail("the packet holds no picture");
    struct Unref {
      Dav1dPicture* p;
      ~Unref() { dav1d_picture_unref(p); }
    } unref{&pic};
    if (pic.p.bpc != 8 || pic.p.layout != DAV1D_PIXEL_LAYOUT_I420) d.fail("not an 8-bit 4:2:0 picture");
    if (d.decoded == 0 && (!pic.frame_hdr || pic.frame_hdr->frame_type != DAV1D_FRAME_TYPE_KEY))
      d.fail("the group does not start with a key frame");
    d.check_picture(pic.p.w, pic.p.h);
    out = planes_to_rgb(d.width, d.height, static_cast<const std::uint8_t*>(pic.data[0]), pic.stride[0],
                        static_cast<const std::uint8_t*>(pic.data[1]),
                        static_cast<const std::uint8_t*>(pic.data[2]), pic.stride[1]);
  } else {
    if (size > 0xFFFFFFFFu) d.fail("a packet too large");
    if (d.decoded == 0) {
      vpx_codec_stream_info_t si{};
      si.sz = sizeof(si);
      if (vpx_codec_peek_stream_info(vpx_codec_vp9_dx(), data, static_cast<unsigned>(size), &si) !=
              VPX_CODEC_OK ||
          !si.is_kf)
        d.fail("the group does not start with a key frame");
    }
    if (vpx_codec_decode(&d.vpx, data, static_cast<unsigned>(size), nullptr, 0) != VPX_CODEC_OK)
      d.fail(fmt::format("damaged data ({})", vpx_codec_error(&d.vpx)));
    vpx_codec_iter_t it = nullptr;
    const vpx_image_t* img = vpx_codec_get_frame(&d.vpx, &it);
    if (!img) d.fail("the packet holds no picture");
    if (img->fmt != VPX_IMG_FMT_I420) d.fail("not an 8-bit 4:2:0 picture");
    d.check_picture(static_cast<int>(img->d_w), static_cast<int>(img->d_h));
    out = planes_to_rgb(d.width, d.height, img->planes[VPX_PLANE_Y], img->stride[VPX_PLANE_Y],
                        img->planes[VPX_PLANE_U], img->planes[VPX_PLANE_V], img->stride[VPX_PLANE_U]);
  }
  ++d.decoded;
  return out;
}

}  // namespace tempomesh
