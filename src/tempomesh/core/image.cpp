#include "tempomesh/core/image.h"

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

Rgb to_rgb(const Vec3& colour) {
  Rgb out{};
  for (int k = 0; k < 3; ++k)
    out[static_cast<std::size_t>(k)] =
        static_cast<std::uint8_t>(std::clamp(std::lround(colour[k]), 0L, 255L));
  return out;
}

}  // namespace tempomesh
