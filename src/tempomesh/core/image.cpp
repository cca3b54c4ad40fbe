#include "tempomesh/core/image.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/parallel.h"

#include <algorithm>
#include <cmath>

namespace tempomesh {

Vec3 sample_bilinear(const Image& image, const Vec2& uv) {
  if (image.empty()) return Vec3::Zero();
  const double x = std::clamp(uv.x() * image.width - 0.5, 0.0, static_cast<double>(image.width - 1));
  const double y =
      std::clamp((1.0 - uv.y()) * image.height - 0.5, 0.0, static_cast<double>(image.height - 1));
  if (!std::isfinite(x) || !std::isfinite(y)) return Vec3::Zero();
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, image.width - 1), y1 = std::min(y0 + 1, image.height - 1);
  const double fx = x - x0, fy = y - y0;
  auto texel = [&](int px, int py) {
    const std::size_t o = image.offset(px, py);
    return Vec3(image.rgb[o], image.rgb[o + 1], image.rgb[o + 2]);
  };
  return (1 - fy) * ((1 - fx) * texel(x0, y0) + fx * texel(x1, y0)) +
         fy * ((1 - fx) * texel(x0, y1) + fx * texel(x1, y1));
}

Rgb sample_bilinear_rgb(const Image& image, const Vec2& uv) {
  if (image.empty()) return {0, 0, 0};
  const float x = std::clamp(static_cast<float>(uv.x()) * static_cast<float>(image.width) - 0.5f, 0.0f,
                             static_cast<float>(image.width - 1));
  const float y = std::clamp((1.0f - static_cast<float>(uv.y())) * static_cast<float>(image.height) - 0.5f,
                             0.0f, static_cast<float>(image.height - 1));
  if (!std::isfinite(x) || !std::isfinite(y)) return {0, 0, 0};
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const std::size_t dx = x0 + 1 < image.width ? 3 : 0;
  const std::size_t dy = y0 + 1 < image.height ? 3 * static_cast<std::size_t>(image.width) : 0;
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  const std::uint8_t* p = image.rgb.data() + image.offset(x0, y0);
  Rgb out{};
  for (std::size_t k = 0; k < 3; ++k) {
    const float v = w00 * p[k] + w10 * p[dx + k] + w01 * p[dy + k] + w11 * p[dx + dy + k];
    out[k] = static_cast<std::uint8_t>(std::min(v + 0.5f, 255.0f));
  }
  return out;
}

Image resample_bilinear(const Image& image, int width, int height) {
  Image out(width, height);
  parallel_for(static_cast<std::size_t>(height), [&](std::size_t b, std::size_t e) {
    for (std::size_t y = b; y < e; ++y)
      for (int x = 0; x < width; ++x) {
        const Vec2 uv((x + 0.5) / width, 1.0 - (static_cast<double>(y) + 0.5) / height);
        out.set(x, static_cast<int>(y), to_rgb(sample_bilinear(image, uv)));
      }
  });
  return out;
}

Rgb to_rgb(const Vec3& colour) {
  Rgb out{};
  for (int k = 0; k < 3; ++k)
    out[static_cast<std::size_t>(k)] =
        static_cast<std::uint8_t>(std::clamp(std::lround(colour[k]), 0L, 255L));
  return out;
}

Vec3 bt709_ycbcr(const Vec3& rgb) {
  const double y = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
  return {y, 128.0 + (rgb[2] - y) / 1.8556, 128.0 + (rgb[0] - y) / 1.5748};
}

Vec3 ycbcr_psnr(const Image& reference, const Image& test) {
  if (reference.width != test.width || reference.height != test.height)
    throw Error("PSNR of images of different sizes");
  Vec3 se = Vec3::Zero();
  const std::size_t n =
      static_cast<std::size_t>(reference.width) * static_cast<std::size_t>(reference.height);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* a = &reference.rgb[3 * i];
    const std::uint8_t* b = &test.rgb[3 * i];
    const Vec3 d = bt709_ycbcr(Vec3(a[0], a[1], a[2])) - bt709_ycbcr(Vec3(b[0], b[1], b[2]));
    se += d.cwiseProduct(d);
  }
  Vec3 out;
  for (int k = 0; k < 3; ++k)
    out[k] = se[k] > 0 && n > 0 ? 10.0 * std::log10(255.0 * 255.0 * static_cast<double>(n) / se[k]) : 99.0;
  return out;
}

}  // namespace tempomesh
