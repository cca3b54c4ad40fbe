// tools/ktx2png under Node: one Liam KTX2 array texture to PNGs, and bad input.
#include "support/cli.h"
#include "support/data.h"
#include "support/shapes.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

/// `p` in single quotes, for a shell command line.
std::string q(const fs::path& p) {
  std::string s(1, '\'');
  s += p.string();
  s += '\'';
  return s;
}

/// Runs `node tools/ktx2png/ktx2png.mjs ARGS` (stderr into stdout), killed after a minute.
test::CliResult ktx2png(const std::string& args) {
  std::string cmd = "cd ";
  cmd += q(TEMPOMESH_SOURCE_DIR);
  cmd += " && timeout -s KILL 60 node tools/ktx2png/ktx2png.mjs ";
  cmd += args;
  cmd += " 2>&1 </dev/null";
  return test::run_shell(cmd);
}

/// Why the tool cannot run here, or empty.
std::string missing_tool() {
  if (std::system("node --version >/dev/null 2>&1") != 0) return "node is not installed (scripts/setup.sh)";
  if (!fs::exists(fs::path(TEMPOMESH_SOURCE_DIR) / "node_modules/three/examples/jsm/libs/basis"))
    return "the three npm package is missing: run npm ci (scripts/setup.sh)";
  return {};
}

TEST(Ktx2Png, LiamArrayTextureGivesFivePngsThatFitItsUvs) {
  if (const std::string why = missing_tool(); !why.empty()) GTEST_SKIP() << why;
  const fs::path liam = test::data_dir() / "liam_volumetric_uvol";
  const fs::path ktx2 = liam / "texture_ktx2-fps30-1k_baseColor_default/00001.ktx2";
  if (!fs::exists(ktx2)) GTEST_SKIP() << "data not found: " << ktx2;
  test::TempDir dir;
  const test::CliResult r = ktx2png(q(ktx2) + " -o " + q(dir / "png") + " --first 5 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"frames\": 5"), std::string::npos) << r.out;
  EXPECT_EQ(test::listing(dir / "png"),
            (std::vector<std::string>{"00005.png", "00006.png", "00007.png", "00008.png", "00009.png"}));
  // Frame 7's texture against frame 7's mesh: with the UVs read from the top
  // (glTF's convention, which these Draco files keep) the corners of the faces
  // fall inside the charts; read as OBJ's v-up they land in the black gutter.
  const Image tex = read_image(dir / "png/00007.png");
  ASSERT_EQ(tex.width, 1024);
  ASSERT_EQ(tex.height, 1024);
  ReadOptions ro;
  ro.uv_from_top = true;
  const Mesh m = read_mesh(liam / "geometry_draco/00007.drc", ro);
  auto dark_share = [&](bool flip) {
    std::size_t dark = 0, n = 0;
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      const Tri& t = m.uv_faces[f];
      const Vec2 c = (m.uvs[t[0]] + m.uvs[t[1]] + m.uvs[t[2]]) / 3.0;
      const Vec2 uv = flip ? Vec2(c.x(), 1.0 - c.y()) : c;
      dark += sample_bilinear(tex, uv).maxCoeff() < 10.0;
      ++n;
    }
    return static_cast<double>(dark) / static_cast<double>(n);
  };
  EXPECT_LT(dark_share(false), 0.01);  // measured 0.000 on frame 0
  EXPECT_GT(dark_share(true), 0.2);    // measured 0.295 on frame 0
}

TEST(Ktx2Png, BadInputGetsOneLineAndWritesNothing) {
  if (const std::string why = missing_tool(); !why.empty()) GTEST_SKIP() << why;
  test::TempDir dir;
  const fs::path out = dir / "png";
  // Not a KTX2 file.
  test::CliResult r = ktx2png(q(dir.write("a.ktx2", "certainly not a texture")) + " -o " + q(out));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("not a KTX2 file"), std::string::npos) << r.out;
  // A KTX2 of another format (VK_FORMAT_R8G8B8A8_SRGB = 43, 4 x 4), not Basis Universal.
  std::string k(80 + 64, '\0');
  const unsigned char id[12] = {0xab, 0x4b, 0x54, 0x58, 0x20, 0x32, 0x30, 0xbb, 0x0d, 0x0a, 0x1a, 0x0a};
  for (int i = 0; i < 12; ++i) k[i] = static_cast<char>(id[i]);
  auto le32 = [&](std::size_t at, std::uint32_t v) {
    for (int b = 0; b < 4; ++b) k[at + b] = static_cast<char>((v >> (8 * b)) & 0xff);
  };
  le32(12, 43);
  le32(16, 1);
  le32(20, 4);
  le32(24, 4);
  r = ktx2png(q(dir.write("rgba.ktx2", k)) + " -o " + q(out));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("Vulkan format 43, not Basis Universal"), std::string::npos) << r.out;
  // A truncated Basis file: the transcoder refuses it.
  const fs::path ktx2 =
      test::data_dir() / "liam_volumetric_uvol/texture_ktx2-fps30-1k_baseColor_default/00000.ktx2";
  if (fs::exists(ktx2)) {
    const std::string bytes = test::read_text(ktx2);
    r = ktx2png(q(dir.write("cut.ktx2", bytes.substr(0, bytes.size() / 3))) + " -o " + q(out));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.out.find("damaged KTX2"), std::string::npos) << r.out;
  }
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1);  // one line
  EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out));
  // Unknown option, no output folder.
  EXPECT_EQ(ktx2png("--bogus").code, 1);
  EXPECT_EQ(ktx2png(q(dir.path())).code, 1);
}

}  // namespace
}  // namespace tempomesh
