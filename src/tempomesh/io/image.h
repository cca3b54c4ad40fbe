// Texture images in and out: PNG and JPEG read, PNG written.
#pragma once

#include "tempomesh/core/image.h"

#include <filesystem>
#include <string>

namespace tempomesh {

/// Largest side and texel count `read_image` accepts (16384 px, 2^28 texels:
/// 805 MB as RGB), checked from the header before any pixel is decoded.
inline constexpr int kMaxImageSide = 16384;
inline constexpr std::size_t kMaxImageTexels = std::size_t{1} << 28;

/// Reads a PNG (libpng) or JPEG (libjpeg-turbo) file, told apart by content,
/// not name, as 8-bit RGB: grey is expanded, alpha composited onto black,
/// 16-bit PNG reduced to 8 bits, the size checked from the header before any
/// pixel is decoded. Throws
/// IoError naming the path and the problem (missing, not a regular file,
/// not an image, too large, damaged).
Image read_image(const std::filesystem::path& path);

/// The same from bytes already read; `name` is used in messages.
Image decode_image(const std::string& bytes, const std::string& name);

/// The texture of `mesh`: its embedded image (`Mesh::texture_data`) or the
/// file it names. Throws IoError when it has neither or the image is bad;
/// `what` (e.g. the frame's file) is named in messages about embedded images.
Image load_texture(const Mesh& mesh, const std::string& what = "embedded texture");

/// `image` as PNG file bytes (libpng's defaults).
std::string encode_png(const Image& image);

/// A baseline JPEG of `image` (libjpeg-turbo; 4:2:0 chroma), quality 1..100.
/// Throws MeshError on an empty image or a quality out of range.
std::string encode_jpeg(const Image& image, int quality = 90);

}  // namespace tempomesh
