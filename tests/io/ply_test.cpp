#include "support/expect.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstring>

namespace tempomesh {
namespace {

using test::expect_read_error;

/// Appends `v` in the given byte order.
template <typename T>
void put(std::string& out, T v, bool big_endian) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

/// A binary PLY of the unit cube with double positions, uchar colours, int indices.
std::string binary_cube(bool big_endian, std::size_t claimed_faces = 12) {
  const Mesh m = test::cube();
  std::string s =
      std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
      " 1.0\ncomment generated\nelement vertex 8\nproperty double x\nproperty double y\nproperty double z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face " +
      std::to_string(claimed_faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < 8; ++i) {
    for (int k = 0; k < 3; ++k) put(s, m.positions[i][k], big_endian);
    for (int k = 0; k < 3; ++k) put(s, static_cast<std::uint8_t>(i * 30 + k), big_endian);
  }
  for (const Tri& t : m.faces) {
    put(s, std::uint8_t{3}, big_endian);
    for (auto v : t) put(s, static_cast<std::int32_t>(v), big_endian);
  }
  return s;
}

TEST(Ply, BinaryBothByteOrders) {
  test::TempDir dir;
  for (bool be : {false, true}) {
    const Mesh m = read_mesh(dir.write(be ? "be.ply" : "le.ply", binary_cube(be)));
    EXPECT_EQ(m.positions, test::cube().positions);
    EXPECT_EQ(m.faces, test::cube().faces);
    ASSERT_EQ(m.colors.size(), 8u);
    EXPECT_EQ(m.colors[2], (Rgb{60, 61, 62}));
  }
}

TEST(Ply, AsciiWithPerVertexUvsAndQuads) {
  test::TempDir dir;
  const Mesh m =
      read_mesh(dir.write("a.ply",
                          "ply\nformat ascii 1.0\ncomment TextureFile skin.png\n"
                          "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                          "property float s\nproperty float t\n"
                          "element face 1\nproperty list uchar int vertex_indices\n"
                          "element extra 2\nproperty int a\nproperty list uchar float b\nend_header\n"
                          "0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n"
                          "4 0 1 2 3\n"
                          "7 2 0.5 0.5\n8 0\n"));
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(m.uvs.size(), 4u);
  EXPECT_EQ(m.uv_faces, m.faces);
  EXPECT_EQ(m.uvs[2], Vec2(1, 1));
  EXPECT_EQ(m.texture_path, (dir.path() / "skin.png").string());
}

TEST(Ply, RoundTripWithPerFaceTexcoordsColoursAndSeams) {
  test::TempDir dir;
  Mesh m = test::cube(2.0, true);
  m.colors.assign(8, Rgb{10, 20, 30});
  m.texture_path = (dir / "t.png").string();
  write_mesh(dir / "c.ply", m);
  const Mesh r = read_mesh(dir / "c.ply");
  EXPECT_EQ(r.positions, m.positions);
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_EQ(r.colors, m.colors);
  EXPECT_EQ(r.texture_path, m.texture_path);
  // Per-face texcoords come back merged: equal UVs share an index again.
  EXPECT_EQ(r.uvs.size(), m.uvs.size());
  ASSERT_EQ(r.uv_faces.size(), m.uv_faces.size());
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_LT((r.uvs[r.uv_faces[f][k]] - m.uvs[m.uv_faces[f][k]]).norm(), 1e-7);  // float in PLY
}

TEST(Ply, VertexQualityIsWrittenAndSkippedOnRead) {
  test::TempDir dir;
  const Mesh m = test::cube();
  WriteOptions o;
  for (std::size_t v = 0; v < m.positions.size(); ++v)
    o.vertex_quality.push_back(0.25f * static_cast<float>(v));
  write_mesh(dir / "q.ply", m, o);
  const Mesh r = read_mesh(dir / "q.ply");  // an unknown property: read past, the rest intact
  EXPECT_EQ(r.positions, m.positions);
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_NE(format_mesh(dir / "q.ply", m, o)[0].bytes.find(
                "property float quality\nproperty float scalar_quality\n"),
            std::string::npos);
  o.vertex_quality_name = "signed distance";  // not a PLY name
  EXPECT_THROW(format_mesh(dir / "bad.ply", m, o), IoError);
  o.vertex_quality_name = "d";
  o.vertex_quality.pop_back();
  EXPECT_THROW(format_mesh(dir / "bad.ply", m, o), IoError);
  EXPECT_EQ(format_mesh(dir / "q.off", m, o).size(), 1u);  // other formats ignore it
}

TEST(Ply, TruncatedBinaryNamesTheElement) {
  test::TempDir dir;
  const std::string full = binary_cube(false);
  expect_read_error(dir.write("t.ply", full.substr(0, full.size() - 7)),
                    {"t.ply", "element 'face' 11", "truncated"});
}

TEST(Ply, LyingElementCount) {
  test::TempDir dir;
  // Claims far more faces than the bytes could hold: refused before allocating.
  expect_read_error(dir.write("lie.ply", binary_cube(false, 4000000000u)), {"lie.ply", "face", "4000000000"});
  // Claims a few more than present: truncated.
  expect_read_error(dir.write("lie2.ply", binary_cube(false, 13)), {"lie2.ply", "element 'face' 12"});
  expect_read_error(
      dir.write("lie3.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
      {"lie3.ply", "element 'face' 1", "end of file"});
}

TEST(Ply, BadInput) {
  test::TempDir dir;
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  expect_read_error(dir.write("idx.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                    {"idx.ply", "element 'face' 0", "out of range"});
  expect_read_error(dir.write("negidx.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
                    {"negidx.ply", "out of range"});
  expect_read_error(dir.write("two.ply", head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n"), {"two.ply", "2 vertices"});
  expect_read_error(dir.write("nan.ply", head + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"),
                    {"nan.ply", "element 'vertex' 1", "non-finite"});
  expect_read_error(dir.write("magic.ply", "plx\n"), {"magic.ply", "not a PLY"});
  expect_read_error(dir.write("noend.ply", "ply\nformat ascii 1.0\n"), {"noend.ply", "end_header"});
  expect_read_error(dir.write("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"),
                    {"fmt.ply", "header line 2"});
  expect_read_error(
      dir.write("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n"),
      {"type.ply", "quad"});
  expect_read_error(dir.write("nov.ply", "ply\nformat ascii 1.0\nend_header\n"),
                    {"nov.ply", "no vertex element"});
}

}  // namespace
}  // namespace tempomesh
