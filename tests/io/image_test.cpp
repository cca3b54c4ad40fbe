#include "tempomesh/io/image.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"

#include <gtest/gtest.h>

#include <stb_image_write.h>
#include <cmath>
#include <random>

#include <string>

namespace tempomesh {
namespace {

Image gradient(int w, int h) {
  Image im(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      im.set(x, y,
             {static_cast<std::uint8_t>(x * 7), static_cast<std::uint8_t>(y * 11),
              static_cast<std::uint8_t>((x + y) % 256)});
  return im;
}

TEST(Image, PngRoundTripIsExact) {
  const Image im = gradient(37, 19);
  test::TempDir dir;
  const auto path = dir.write("g.png", encode_png(im));
  const Image back = read_image(path);
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 19);
  EXPECT_EQ(back.rgb, im.rgb);
}

TEST(Image, JpegIsReadByContent) {
  // A JPEG (from Debian's stb_image_write) under a .png name: told apart by content, not by the name.
  const Image im = gradient(32, 16);
  std::string jpg;
  auto append = [](void* c, void* d, int n) {
    static_cast<std::string*>(c)->append(static_cast<char*>(d), n);
  };
  ASSERT_TRUE(stbi_write_jpg_to_func(append, &jpg, im.width, im.height, 3, im.rgb.data(), 95));
  test::TempDir dir;
  const Image back = read_image(dir.write("really_a_jpeg.png", jpg));
  ASSERT_EQ(back.width, 32);
  ASSERT_EQ(back.height, 16);
  double err = 0.0;
  for (std::size_t i = 0; i < im.rgb.size(); ++i)
    err = std::max(err, std::abs(double(im.rgb[i]) - back.rgb[i]));
  EXPECT_LT(err, 40.0);  // lossy, but the same picture
}

TEST(Image, BilinearHitsTexelCentresAndBlendsBetween) {
  Image im(2, 2);
  im.set(0, 0, {0, 0, 0});       // top left: u = 0.25, v = 0.75
  im.set(1, 0, {100, 0, 0});     // top right
  im.set(0, 1, {0, 200, 0});     // bottom left: u = 0.25, v = 0.25
  im.set(1, 1, {100, 200, 40});  // bottom right
  EXPECT_TRUE(sample_bilinear(im, {0.25, 0.75}).isApprox(Vec3(0, 0, 0)));
  EXPECT_TRUE(sample_bilinear(im, {0.75, 0.25}).isApprox(Vec3(100, 200, 40)));
  EXPECT_TRUE(sample_bilinear(im, {0.5, 0.5}).isApprox(Vec3(50, 100, 10)));
  EXPECT_TRUE(sample_bilinear(im, {0.5, 0.75}).isApprox(Vec3(50, 0, 0)));
  // Outside [0, 1]: the edge texels.
  EXPECT_TRUE(sample_bilinear(im, {-3.0, 9.0}).isApprox(Vec3(0, 0, 0)));
  EXPECT_TRUE(sample_bilinear(im, {2.0, -1.0}).isApprox(Vec3(100, 200, 40)));
}

TEST(Image, SinglePrecisionBilinearIsWithinOneLevelOfTheDoubleOne) {
  Image im(37, 23);  // odd sizes: the last row and column have no right or lower neighbour
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> level(0, 255);
  for (std::uint8_t& b : im.rgb) b = static_cast<std::uint8_t>(level(rng));
  std::uniform_real_distribution<double> uv(-0.1, 1.1);
  int exact = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec2 at(uv(rng), uv(rng));
    const Rgb fast = sample_bilinear_rgb(im, at), slow = to_rgb(sample_bilinear(im, at));
    for (std::size_t c = 0; c < 3; ++c) ASSERT_LE(std::abs(int{fast[c]} - int{slow[c]}), 1) << at.transpose();
    exact += fast == slow;
  }
  EXPECT_GT(exact, 19000);  // rounding differs only at half levels
  EXPECT_EQ(sample_bilinear_rgb(im, {0.0, 1.0}), im.at(0, 0));
  EXPECT_EQ(sample_bilinear_rgb(Image{}, {0.5, 0.5}), (Rgb{0, 0, 0}));
  EXPECT_EQ(sample_bilinear_rgb(im, {std::nan(""), 0.5}), (Rgb{0, 0, 0}));
}

/// CRC-32 as PNG chunks use it (ISO 3309).
std::uint32_t crc32(const std::string& bytes) {
  std::uint32_t c = 0xffffffffu;
  for (const char ch : bytes) {
    c ^= static_cast<unsigned char>(ch);
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xffffffffu;
}

TEST(Image, BadFilesGetOneLineErrors) {
  test::TempDir dir;
  auto message = [&](const std::filesystem::path& p) {
    try {
      (void)read_image(p);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(dir / "missing.png").find("missing.png"), std::string::npos);
  EXPECT_NE(message(dir.write("t.png", "this is text")).find("not a PNG or JPEG"), std::string::npos);
  const std::string jpeg = message(dir.write("cut.jpg", std::string("\xff\xd8\xff\xe0\x00\x10JFIF", 10)));
  EXPECT_NE(jpeg.find("damaged JPEG"), std::string::npos) << jpeg;
  const std::string png = encode_png(gradient(64, 64));
  EXPECT_NE(message(dir.write("cut.png", png.substr(0, png.size() / 2))).find("damaged PNG"),
            std::string::npos);
  // A header claiming 20000 x 20000 pixels: refused from the header, before any pixel is decoded.
  std::string big = png;
  auto be32 = [&](std::size_t at, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) big[at + k] = static_cast<char>((v >> (24 - 8 * k)) & 0xff);
  };
  be32(16, 20000);
  be32(20, 20000);
  be32(29, crc32(big.substr(12, 17)));  // the IHDR chunk's CRC, so that only the size is wrong
  const std::string m = message(dir.write("big.png", big));
  EXPECT_NE(m.find("big.png"), std::string::npos) << m;
  EXPECT_NE(m.find("20000 x 20000 pixels is beyond the limit"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
  const std::string folder = message(dir.path());
  EXPECT_NE(folder.find(dir.path().string()), std::string::npos) << folder;
  EXPECT_NE(folder, "no error");
}

TEST(Image, EncodeRefusesAnEmptyImage) {
  EXPECT_THROW((void)encode_png(Image()), MeshError);
  EXPECT_THROW((void)encode_jpeg(Image()), MeshError);
  Image bad(4, 4);
  bad.rgb.resize(5);
  EXPECT_THROW((void)encode_png(bad), MeshError);
  EXPECT_THROW((void)encode_jpeg(bad), MeshError);
  EXPECT_THROW((void)encode_jpeg(gradient(8, 8), 0), MeshError);
}

TEST(Image, JpegRoundTripsCloseAndSmallerAtLowerQuality) {
  Image im(64, 48);  // smooth, as a texture is
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      im.set(x, y,
             {static_cast<std::uint8_t>(60 + 2 * x), static_cast<std::uint8_t>(40 + 3 * y),
              static_cast<std::uint8_t>(128 + 60 * std::sin(0.2 * (x + y)))});
  const std::string q90 = encode_jpeg(im), q50 = encode_jpeg(im, 50);
  EXPECT_EQ(q90.substr(0, 2), "\xff\xd8");
  EXPECT_LT(q50.size(), q90.size());
  const Image back = decode_image(q90, "q90.jpg");
  ASSERT_EQ(back.width, 64);
  ASSERT_EQ(back.height, 48);
  double sum = 0;
  for (std::size_t i = 0; i < im.rgb.size(); ++i) sum += std::abs(double(back.rgb[i]) - double(im.rgb[i]));
  const double mean = sum / static_cast<double>(im.rgb.size());
  EXPECT_GT(mean, 0.0);  // lossy
  EXPECT_LE(mean, 2.0);
}

}  // namespace
}  // namespace tempomesh
