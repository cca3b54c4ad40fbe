// The texture track's codecs side by side (docs/BENCHMARKS.md, "Texture video"):
// folders of atlases (PNG, one per frame) coded group by group (closed GOPs at
// the given key frames) by AV1 (libaom -> dav1d) and VP9 (libvpx), at several
// bit rates and speeds, in one run; per configuration the rate, the Y/Cb/Cr PSNR
// of the decoded atlases against their sources and the encode and decode time.
// Two folders with the same frames (the re-baked atlases and the input's own)
// measure what temporal consistency saves.
// With TEMPOMESH_BENCH_X264 (x264 is GPL: this benchmark only, never the
// product), codec "h264" too: libx264 with the same closed group per key frame
// (tune zerolatency: no B-frames, no look-ahead, as the AV1/VP9 encoders run in
// real time with no lag), its own reconstruction measured (a decoder's output
// is bit-exact to it).
// Usage: texture_video DIR... [--keys 0,15,...] [--group N] [--fps 30]
//        [--codecs av1,vp9,h264] [--bitrates 500,1000,2000] [--speeds 6] [--size N] [--frames N]
#include "tempomesh/core/error.h"
#include "tempomesh/core/image.h"
#include "tempomesh/io/image.h"
#include "tempomesh/video/video.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#ifdef TEMPOMESH_BENCH_X264
#include <x264.h>
#endif

using namespace tempomesh;

namespace {

#ifdef TEMPOMESH_BENCH_X264
/// One closed group coded by x264 at `kbps` (ABR), speed as x264's preset
/// name; returns the bytes and the reconstructed pictures.
std::size_t x264_group(const std::vector<Image>& pictures, std::size_t begin, std::size_t end, double fps,
                       int kbps, const std::string& preset, std::vector<Image>& recon) {
  const int w = pictures[begin].width, h = pictures[begin].height;
  x264_param_t p;
  if (x264_param_default_preset(&p, preset.c_str(), "zerolatency") < 0)
    throw Error("x264: unknown preset " + preset);
  p.i_width = w;
  p.i_height = h;
  p.i_csp = X264_CSP_I420;
  p.i_fps_num = static_cast<std::uint32_t>(std::lround(fps * 1000));
  p.i_fps_den = 1000;
  p.i_keyint_max = static_cast<int>(end - begin);
  p.b_intra_refresh = 0;
  p.rc.i_rc_method = X264_RC_ABR;
  p.rc.i_bitrate = kbps;
  p.b_full_recon = 1;
  p.i_threads = 2;
  p.vui.i_colorprim = 1;  // BT.709, studio range, as the AV1/VP9 tracks signal
  p.vui.i_transfer = 1;
  p.vui.i_colmatrix = 1;
  p.vui.b_fullrange = 0;
  p.i_log_level = X264_LOG_ERROR;
  x264_param_apply_profile(&p, "high");
  x264_t* enc = x264_encoder_open(&p);
  if (!enc) throw Error("x264: the encoder did not open");
  std::size_t bytes = 0;
  x264_picture_t in, out;
  x264_picture_init(&in);
  in.img.i_csp = X264_CSP_I420;
  in.img.i_plane = 3;
  auto take = [&](int size, x264_picture_t& pic) {
    if (size <= 0) return;
    bytes += static_cast<std::size_t>(size);
    Yuv420 yuv;
    yuv.width = w;
    yuv.height = h;
    // The reconstruction comes in x264's own layout: NV12 (chroma interleaved) or I420.
    const int csp = pic.img.i_csp & X264_CSP_MASK;
    if (csp != X264_CSP_NV12 && csp != X264_CSP_I420)
      throw Error("x264: an unexpected reconstruction layout");
    yuv.y.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    yuv.u.resize(yuv.y.size() / 4);
    yuv.v.resize(yuv.y.size() / 4);
    for (int y = 0; y < h; ++y)
      std::copy_n(pic.img.plane[0] + static_cast<std::ptrdiff_t>(y) * pic.img.i_stride[0], w,
                  yuv.y.begin() + static_cast<std::ptrdiff_t>(y) * w);
    for (int y = 0; y < h / 2; ++y)
      for (int x = 0; x < w / 2; ++x) {
        const auto o =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(w / 2) + static_cast<std::size_t>(x);
        if (csp == X264_CSP_NV12) {
          const std::uint8_t* row = pic.img.plane[1] + static_cast<std::ptrdiff_t>(y) * pic.img.i_stride[1];
          yuv.u[o] = row[2 * x];
          yuv.v[o] = row[2 * x + 1];
        } else {
          yuv.u[o] = pic.img.plane[1][static_cast<std::ptrdiff_t>(y) * pic.img.i_stride[1] + x];
          yuv.v[o] = pic.img.plane[2][static_cast<std::ptrdiff_t>(y) * pic.img.i_stride[2] + x];
        }
      }
    recon.push_back(yuv420_to_rgb(yuv));
  };
  x264_nal_t* nal = nullptr;
  int nals = 0;
  for (std::size_t k = begin; k < end; ++k) {
    Yuv420 yuv = rgb_to_yuv420(pictures[k]);
    in.img.plane[0] = yuv.y.data();
    in.img.plane[1] = yuv.u.data();
    in.img.plane[2] = yuv.v.data();
    in.img.i_stride[0] = w;
    in.img.i_stride[1] = in.img.i_stride[2] = w / 2;
    in.i_pts = static_cast<std::int64_t>(k - begin);
    in.i_type = k == begin ? X264_TYPE_IDR : X264_TYPE_AUTO;
    take(x264_encoder_encode(enc, &nal, &nals, &in, &out), out);
  }
  while (x264_encoder_delayed_frames(enc) > 0)
    take(x264_encoder_encode(enc, &nal, &nals, nullptr, &out), out);
  x264_encoder_close(enc);
  if (recon.size() != end - begin) throw Error("x264: a picture is missing from the group");
  return bytes;
}
#endif

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string t; std::getline(ss, t, ',');) out.push_back(t);
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> dirs, codecs = {"av1", "vp9"}, bitrates = {"1000", "2000", "4000"},
                                 speeds = {"-1"};
  std::vector<std::size_t> keys;
  std::size_t group = 15, max_frames = 0;
  double fps = 30.0;
  int size = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw Error(a + ": a value is missing");
      return argv[++i];
    };
    if (a == "--keys") {
      for (const std::string& k : split(next())) keys.push_back(std::stoul(k));
    } else if (a == "--group") {
      group = std::stoul(next());
    } else if (a == "--fps") {
      fps = std::stod(next());
    } else if (a == "--codecs") {
      codecs = split(next());
    } else if (a == "--bitrates") {
      bitrates = split(next());
    } else if (a == "--speeds") {
      speeds = split(next());
    } else if (a == "--size") {
      size = std::stoi(next());
    } else if (a == "--frames") {
      max_frames = std::stoul(next());
    } else {
      dirs.push_back(a);
    }
  }
  if (dirs.empty()) {
    std::fprintf(stderr, "usage: %s DIR... [--keys 0,15] [--group 15] [--codecs av1,vp9] [--bitrates ...]\n",
                 argv[0]);
    return 2;
  }
  try {
    for (const std::string& dir : dirs) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().extension() == ".png") files.push_back(e.path());
      std::sort(files.begin(), files.end());
      if (max_frames > 0 && files.size() > max_frames) files.resize(max_frames);
      if (files.empty()) throw Error(dir + ": no PNG files");
      std::vector<Image> frames;
      for (const auto& f : files) frames.push_back(read_image(f.string()));
      int w = frames[0].width, h = frames[0].height;
      if (size > 0) {
        const double s = static_cast<double>(size) / std::max(w, h);
        w = 2 * static_cast<int>(std::lround(w * s / 2));
        h = 2 * static_cast<int>(std::lround(h * s / 2));
      }
      for (Image& f : frames)
        if (f.width != w || f.height != h) f = resample_bilinear(f, w, h);
      // Groups: from --keys, else every --group frames.
      std::vector<std::size_t> starts = keys;
      if (starts.empty())
        for (std::size_t k = 0; k < frames.size(); k += group) starts.push_back(k);
      starts.push_back(frames.size());
      std::printf("%s: %zu frames of %dx%d, %zu groups\n", dir.c_str(), frames.size(), w, h,
                  starts.size() - 1);
      std::printf(
          "| codec | speed | target kbit/s | kbit/s | Y PSNR | Cb PSNR | Cr PSNR | encode s/frame | decode "
          "ms/frame |\n");
      std::printf("|---|---|---|---|---|---|---|---|---|\n");
      for (const std::string& c : codecs)
        for (const std::string& sp : speeds)
          for (const std::string& br : bitrates) {
            if (c == "h264") {
#ifdef TEMPOMESH_BENCH_X264
              const std::string preset = sp == "-1" ? "veryfast" : sp;
              std::size_t bytes = 0;
              Vec3 psnr_sum = Vec3::Zero();
              const auto t0 = std::chrono::steady_clock::now();
              for (std::size_t g = 0; g + 1 < starts.size(); ++g) {
                std::vector<Image> recon;
                bytes += x264_group(frames, starts[g], starts[g + 1], fps, std::stoi(br), preset, recon);
                for (std::size_t k = starts[g]; k < starts[g + 1]; ++k)
                  psnr_sum += ycbcr_psnr(frames[k], recon[k - starts[g]]);
              }
              const double n = static_cast<double>(frames.size());
              const Vec3 psnr = psnr_sum / n;
              std::printf("| h264 (x264) | %s | %s | %.0f | %.2f | %.2f | %.2f | %.3f | (not measured) |\n",
                          preset.c_str(), br.c_str(), 8.0 * static_cast<double>(bytes) * fps / n / 1000.0,
                          psnr[0], psnr[1], psnr[2], seconds_since(t0) / n);
              std::fflush(stdout);
              continue;
#else
              throw Error("h264: build with -DTEMPOMESH_BENCH_X264=ON (x264 is GPL: benchmarks only)");
#endif
            }
            VideoEncoderOptions o;
            o.codec = parse_video_codec(c).value();
            o.width = w;
            o.height = h;
            o.fps = fps;
            o.bitrate_kbps = std::stoi(br);
            o.speed = std::stoi(sp);
            std::size_t bytes = 0;
            double enc = 0.0, dec = 0.0;
            Vec3 psnr_sum = Vec3::Zero();
            auto t0 = std::chrono::steady_clock::now();
            const auto packets =
                encode_track(frames, std::vector<std::size_t>(starts.begin(), starts.end() - 1), o);
            enc = seconds_since(t0);
            // Each group decoded on its own, by a fresh decoder.
            for (std::size_t g = 0; g + 1 < starts.size(); ++g) {
              VideoGroupDecoder d(o.codec, w, h);
              for (std::size_t k = starts[g]; k < starts[g + 1]; ++k) {
                bytes += packets[k].size();
                t0 = std::chrono::steady_clock::now();
                const Image out = d.decode(packets[k].data(), packets[k].size());
                dec += seconds_since(t0);
                psnr_sum += ycbcr_psnr(frames[k], out);
              }
            }
            const double n = static_cast<double>(frames.size());
            const Vec3 psnr = psnr_sum / n;
            std::printf("| %s | %s | %s | %.0f | %.2f | %.2f | %.2f | %.3f | %.1f |\n", c.c_str(), sp.c_str(),
                        br.c_str(), 8.0 * static_cast<double>(bytes) * fps / n / 1000.0, psnr[0], psnr[1],
                        psnr[2], enc / n, 1e3 * dec / n);
            std::fflush(stdout);
          }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "texture_video: %s\n", e.what());
    return 1;
  }
  return 0;
}
