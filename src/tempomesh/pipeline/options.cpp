#include "tempomesh/pipeline/options.h"

#include "tempomesh/audio/opus.h"

#include "tempomesh/core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace tempomesh {

void check_options(const PipelineOptions& o) {
  const auto refuse = [](const char* option, const std::string& value, const std::string& range) {
    throw UsageError(fmt::format("{} {}: out of range ({})", option, value, range));
  };
  if (!(o.fps == 0 || (o.fps > 0 && std::isfinite(o.fps))))
    refuse("--fps", fmt::format("{}", o.fps), "a positive number");
  if (!(o.tolerance >= 0 && std::isfinite(o.tolerance)))
    refuse("--tolerance", fmt::format("{}", o.tolerance), "a length >= 0; 0: a share of the diagonal");
  if (!(o.tolerance_share > 0 && o.tolerance_share < kMaxToleranceShare))
    refuse("--tolerance-share", fmt::format("{}", o.tolerance_share),
           fmt::format("more than 0, less than {}", kMaxToleranceShare));
  if (o.uv_bits < kMinUvBits || o.uv_bits > kMaxUvBits)
    refuse("--uv-bits", fmt::format("{}", o.uv_bits), fmt::format("{} to {}", kMinUvBits, kMaxUvBits));
  const TextureTrackOptions& t = o.texture;
  if (t.size != 0 && (t.size < kMinVideoSide || t.size > kMaxVideoSide))
    refuse("--texture-size", fmt::format("{}", t.size),
           fmt::format("0 (the input's) or {} to {} texels", kMinVideoSide, kMaxVideoSide));
  if (t.bitrate_kbps < kMinVideoKbps || t.bitrate_kbps > kMaxVideoKbps)
    refuse("--texture-bitrate", fmt::format("{}", t.bitrate_kbps),
           fmt::format("{} to {} kbit/s", kMinVideoKbps, kMaxVideoKbps));
  if (t.quantizer < -1 || t.quantizer > kMaxQuantizer)
    refuse("--texture-quantizer", fmt::format("{}", t.quantizer), fmt::format("0 to {}", kMaxQuantizer));
  if (t.speed < -1 || t.speed > kMaxVideoSpeed)
    refuse("--texture-speed", fmt::format("{}", t.speed),
           fmt::format("-1 (the codec's default) or 0 to {}", kMaxVideoSpeed));
  const SoundTrackOptions& a = o.sound;
  if (!std::isfinite(a.offset)) refuse("--audio-offset", fmt::format("{}", a.offset), "a number of seconds");
  if (a.bitrate_kbps != 0 && (a.bitrate_kbps < kMinSoundKbps || a.bitrate_kbps > kMaxSoundKbps))
    refuse("--audio-bitrate", fmt::format("{}", a.bitrate_kbps),
           fmt::format("0 (48 mono, 80 stereo) or {} to {} kbit/s", kMinSoundKbps, kMaxSoundKbps));
}

double tolerance_of(const PipelineOptions& options, double diagonal) {
  return options.tolerance > 0 ? options.tolerance : options.tolerance_share * diagonal;
}

std::pair<int, int> atlas_size(int size, int width, int height) {
  const int longest = std::max(width, height);
  const int side = size > 0 ? std::min(size, longest) : std::min(longest, kDefaultMaxTextureSide);
  const double scale = static_cast<double>(side) / longest;
  const auto even = [&](int n) {
    return std::max(kMinVideoSide, 2 * static_cast<int>(std::lround(n * scale / 2)));
  };
  return {even(width), even(height)};
}

PipelineOptions rendition_options(const PipelineOptions& base, const Rendition& step) {
  PipelineOptions o = base;
  o.tolerance = 0.0;
  o.tolerance_share = step.tolerance_share;
  o.texture.size = step.texture_size;
  o.texture.bitrate_kbps = step.texture_kbps;
  return o;
}

std::vector<Rendition> default_ladder() {
  return {
      {1.0, 2.5e-4, 1024, 6000}, {1.0, 5e-4, 1024, 2800}, {0.6, 5e-4, 1024, 1300}, {0.4, 7.5e-4, 512, 600}};
}

std::string ladder_step_text(const Rendition& r) {
  return fmt::format("{}:{}:{}:{}", r.key_ratio, r.tolerance_share, r.texture_size, r.texture_kbps);
}

std::vector<Rendition> parse_ladder(const std::string& text) {
  std::vector<Rendition> out;
  std::stringstream steps(text);
  for (std::string step; std::getline(steps, step, ',');) {
    Rendition r;
    char c1 = 0, c2 = 0, c3 = 0;
    std::istringstream in(step);
    in >> r.key_ratio >> c1 >> r.tolerance_share >> c2 >> r.texture_size >> c3 >> r.texture_kbps;
    if (!in || c1 != ':' || c2 != ':' || c3 != ':' || !in.eof())
      throw UsageError(fmt::format(
          "--ladder: step \"{}\" is not key_ratio:tolerance_share:texture_size:texture_kbps", step));
    // The overrides' ranges are the options' own; a step's atlas has a size.
    try {
      if (!(r.key_ratio > 0.0 && r.key_ratio <= 1.0))
        throw Error(fmt::format("key ratio {}: out of range (more than 0, at most 1)", r.key_ratio));
      if (r.texture_size == 0) throw Error("texture size 0: a step names its atlas's size");
      check_options(rendition_options(PipelineOptions{}, r));
    } catch (const Error& e) {
      throw UsageError(fmt::format("--ladder: step \"{}\": {}", step, e.what()));
    }
    out.push_back(r);
  }
  if (out.empty()) throw UsageError("--ladder: no steps");
  if (out.size() > 16) throw UsageError("--ladder: at most 16 steps");
  return out;
}

}  // namespace tempomesh
