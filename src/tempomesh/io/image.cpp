#include "tempomesh/io/image.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/files.h"

#include <fmt/format.h>
#include <png.h>
#include <turbojpeg.h>

#include <cstring>
#include <memory>

// PNG through libpng's simplified API and JPEG through libjpeg-turbo's
// TurboJPEG API, both from Debian and both fuzzed for years (OSS-Fuzz).
// stb_image (Debian 12 ships 2.27) was tried first and dropped: fuzzing it
// found a heap overflow in its JPEG Huffman tables within seconds, and its
// author does not recommend it for untrusted input.

namespace tempomesh {
namespace {

void check_size(std::size_t w, std::size_t h, const std::string& name) {
  if (w == 0 || h == 0 || w > static_cast<std::size_t>(kMaxImageSide) ||
      h > static_cast<std::size_t>(kMaxImageSide) || w * h > kMaxImageTexels)
    throw IoError(fmt::format("{}: image of {} x {} pixels is beyond the limit ({} per side)", name, w, h,
                              kMaxImageSide));
}

Image decode_png(const std::string& bytes, const std::string& name) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size()))
    throw IoError(fmt::format("{}: damaged PNG ({})", name, png.message));
  const std::unique_ptr<png_image, void (*)(png_image*)> guard(&png, png_image_free);
  check_size(png.width, png.height, name);
  // Alpha is dropped by compositing onto black (a texture's transparent gutter reads as black).
  png.format = PNG_FORMAT_RGB;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  png_color black{0, 0, 0};
  if (!png_image_finish_read(&png, &black, image.rgb.data(), 0, nullptr))
    throw IoError(fmt::format("{}: damaged PNG ({})", name, png.message));
  return image;
}

Image decode_jpeg(const std::string& bytes, const std::string& name) {
  const std::unique_ptr<void, int (*)(tjhandle)> tj(tjInitDecompress(), tjDestroy);
  if (!tj) throw IoError(fmt::format("{}: the JPEG decoder could not start", name));
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const auto size = static_cast<unsigned long>(bytes.size());
  int w = 0, h = 0, subsampling = 0, colorspace = 0;
  if (tjDecompressHeader3(tj.get(), data, size, &w, &h, &subsampling, &colorspace) != 0)
    throw IoError(fmt::format("{}: damaged JPEG ({})", name, tjGetErrorStr2(tj.get())));
  if (w <= 0 || h <= 0) throw IoError(fmt::format("{}: damaged JPEG (no image size)", name));
  check_size(static_cast<std::size_t>(w), static_cast<std::size_t>(h), name);
  Image image(w, h);
  if (tjDecompress2(tj.get(), data, size, image.rgb.data(), w, w * 3, h, TJPF_RGB, TJFLAG_ACCURATEDCT) != 0 &&
      tjGetErrorCode(tj.get()) == TJERR_FATAL)
    throw IoError(fmt::format("{}: damaged JPEG ({})", name, tjGetErrorStr2(tj.get())));
  return image;
}

}  // namespace

Image decode_image(const std::string& bytes, const std::string& name) {
  const auto byte = [&](std::size_t i) {
    return i < bytes.size() ? static_cast<unsigned char>(bytes[i]) : 0;
  };
  if (byte(0) == 0x89 && byte(1) == 'P' && byte(2) == 'N' && byte(3) == 'G') return decode_png(bytes, name);
  if (byte(0) == 0xff && byte(1) == 0xd8 && byte(2) == 0xff) return decode_jpeg(bytes, name);
  throw IoError(fmt::format("{}: not a PNG or JPEG image", name));
}

Image read_image(const std::filesystem::path& path) {
  return decode_image(read_regular_file(path), path.string());
}

Image load_texture(const Mesh& mesh, const std::string& what) {
  if (!mesh.texture_path.empty()) return read_image(mesh.texture_path);
  if (mesh.texture_data) return decode_image(*mesh.texture_data, what + " (embedded image)");
  throw IoError(what + ": no texture");
}

std::string encode_png(const Image& image) {
  if (image.empty() || image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    throw MeshError("encode_png: empty image or pixel count not width x height");
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  // One pass into a buffer of the largest size a PNG of it can have (asking
  // libpng for the exact size first would compress the image twice).
  png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(png);
  std::string out(size, '\0');
  if (!png_image_write_to_memory(&png, out.data(), &size, 0, image.rgb.data(), 0, nullptr))
    throw MeshError(fmt::format("encode_png: {}", png.message));
  out.resize(size);
  return out;
}

std::string encode_jpeg(const Image& image, int quality) {
  if (image.empty() || image.rgb.size() != static_cast<std::size_t>(image.width) * image.height * 3)
    throw MeshError("encode_jpeg: empty image or pixel count not width x height");
  if (quality < 1 || quality > 100)
    throw MeshError(fmt::format("encode_jpeg: quality {} is not 1..100", quality));
  const std::unique_ptr<void, int (*)(tjhandle)> tj(tjInitCompress(), tjDestroy);
  if (!tj) throw MeshError("encode_jpeg: the JPEG encoder could not start");
  unsigned char* out = nullptr;
  unsigned long size = 0;  // NOLINT(google-runtime-int): libjpeg-turbo's type
  if (tjCompress2(tj.get(), image.rgb.data(), image.width, image.width * 3, image.height, TJPF_RGB, &out,
                  &size, TJSAMP_420, quality, TJFLAG_ACCURATEDCT) != 0) {
    tjFree(out);
    throw MeshError(fmt::format("encode_jpeg: {}", tjGetErrorStr2(tj.get())));
  }
  std::string bytes(reinterpret_cast<const char*>(out), size);
  tjFree(out);
  return bytes;
}

}  // namespace tempomesh
