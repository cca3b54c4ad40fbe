// An 8-bit RGB image (a texture atlas) and bilinear lookup by UV.
#pragma once

#include "tempomesh/core/mesh.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tempomesh {

/// An 8-bit RGB raster, row by row from the top row, 3 bytes per texel.
/// Texture coordinates follow `Mesh`: u to the right, v up, so v = 1 is the
/// top row (as OBJ, PLY and the glTF readers hand them over).
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< width * height * 3 bytes.

  Image() = default;
  Image(int w, int h)
      : width(w), height(h), rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0) {}

  [[nodiscard]] bool empty() const { return width <= 0 || height <= 0; }
  [[nodiscard]] std::size_t offset(int x, int y) const {
    return (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3;
  }
  [[nodiscard]] Rgb at(int x, int y) const {
    const std::size_t o = offset(x, y);
    return {rgb[o], rgb[o + 1], rgb[o + 2]};
  }
  void set(int x, int y, const Rgb& c) {
    const std::size_t o = offset(x, y);
    rgb[o] = c[0];
    rgb[o + 1] = c[1];
    rgb[o + 2] = c[2];
  }
};

/// The texture's colour at `uv` (0..255 per channel), bilinear between the four
/// nearest texel centres; coordinates outside [0, 1] clamp to the edge texels.
/// Texel (x, y) has its centre at u = (x + 1/2) / width, v = 1 - (y + 1/2) / height.
Vec3 sample_bilinear(const Image& image, const Vec2& uv);

/// The same rounded to 8 bits, in single precision (within one level of
/// `to_rgb(sample_bilinear(...))`; several times faster, for re-baking every texel).
Rgb sample_bilinear_rgb(const Image& image, const Vec2& uv);

/// `image` resampled to `width` x `height`: each new texel centre's bilinear
/// sample (a 2x reduction averages 2 x 2 texels). Parallel over rows.
Image resample_bilinear(const Image& image, int width, int height);

/// A colour of 0..255 per channel rounded to 8 bits (clamped).
Rgb to_rgb(const Vec3& colour);

/// BT.709 Y, Cb, Cr of an RGB colour (0..255 per channel), full range: Y in
/// 0..255, Cb and Cr in 0..255 centred on 128 (the scale of 8-bit PSNR).
Vec3 bt709_ycbcr(const Vec3& rgb);

/// PSNR (dB, peak 255) of each BT.709 channel (Y, Cb, Cr) of `test` against
/// `reference` over every texel (the same size); 99 for a channel that agrees exactly.
Vec3 ycbcr_psnr(const Image& reference, const Image& test);

}  // namespace tempomesh
