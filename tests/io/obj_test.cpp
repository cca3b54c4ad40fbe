#include "support/expect.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace tempomesh {
namespace {

/// Expects read_mesh(path) to throw IoError whose message holds every fragment.
using test::expect_read_error;

TEST(Obj, ReadsPositionsUvsNormalsAndPolygons) {
  test::TempDir dir;
  const auto p = dir.write("quad.obj",
                           "# a quad and a triangle\n"
                           "mtllib m.mtl\nusemtl skin\n"
                           "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\n"
                           "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
                           "vn 0 0 1\n"
                           "g part\ns off\n"
                           "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
                           "f -4/-4/1 5/5/1 -3/-3/1\n");
  dir.write("m.mtl", "newmtl other\nmap_Kd other.png\nnewmtl skin\nmap_Kd -s 1 1 1 tex/skin.png\n");
  const Mesh m = read_mesh(p);
  EXPECT_EQ(m.positions.size(), 5u);
  ASSERT_EQ(m.faces.size(), 3u);  // quad fan-triangulated
  EXPECT_EQ(m.faces[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.faces[1], (Tri{0, 2, 3}));
  EXPECT_EQ(m.faces[2], (Tri{1, 4, 2}));  // negative indices are relative
  EXPECT_EQ(m.uvs.size(), 5u);
  EXPECT_EQ(m.uv_faces[2], (Tri{1, 4, 2}));
  EXPECT_EQ(m.normals.size(), 1u);
  EXPECT_EQ(m.normal_faces[1], (Tri{0, 0, 0}));
  EXPECT_EQ(m.material_name, "skin");
  EXPECT_EQ(m.texture_path, (dir.path() / "tex/skin.png").string());
}

TEST(Obj, SeveralTexturedMaterialsAreAWarningOnce) {
  test::TempDir dir;
  dir.write("two.mtl", "newmtl a\nmap_Kd a.png\nnewmtl b\nmap_Kd b.png\nnewmtl c\nmap_Kd a.png\n");
  const std::string body =
      "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n";
  const auto p = dir.write("two.obj", body + "usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 2/2 4/4 3/3\n");
  // Materials that share one texture are no loss: no warning.
  const auto same = dir.write("same.obj", body + "usemtl a\nf 1/1 2/2 3/3\nusemtl c\nf 2/2 4/4 3/3\n");
  testing::internal::CaptureStderr();
  const Mesh one = read_mesh(same);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(one.texture_path, (dir.path() / "a.png").string());
  testing::internal::CaptureStderr();
  const Mesh m = read_mesh(p);
  const Mesh again = read_mesh(p);  // a sequence of such frames: said once
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(m.texture_path, (dir.path() / "a.png").string());  // the first material's
  EXPECT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(again.faces, m.faces);
  EXPECT_NE(err.find("tempomesh: warning: " + p.string() +
                     ": its faces use 2 materials and 2 textures between them"),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(Obj, AFirstMaterialWithoutTextureIsAWarningToo) {
  // Frames of one folder, each with its own MTL (as `tempomesh sample` writes them): said once.
  test::TempDir dir;
  const std::string body =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl\nusemtl plain\n"
      "f 1/1 2/2 3/3\nusemtl skin\nf 1/1 3/3 2/2\n";
  testing::internal::CaptureStderr();
  for (const char* name : {"00000", "00001"}) {
    dir.write(std::string(name) + ".mtl", "newmtl plain\nKd 1 1 1\nnewmtl skin\nmap_Kd skin.png\n");
    const Mesh m =
        read_mesh(dir.write(std::string(name) + ".obj", "mtllib " + std::string(name) + ".mtl\n" + body));
    EXPECT_EQ(m.material_name, "plain");  // the bare usemtl names nothing
    EXPECT_TRUE(m.texture_path.empty());
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("00000.obj: its faces use 2 materials and 1 texture between them; only the first "
                     "material's texture (none) is kept"),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(Obj, RoundTripKeepsUvSeamsApartFromPositions) {
  test::TempDir dir;
  Mesh m = test::cube(1.5, true);
  m.texture_path = (dir / "texture.png").string();
  // write_mesh names every file it wrote: the OBJ and, with a texture, its MTL.
  EXPECT_EQ(write_mesh(dir / "cube.obj", m),
            (std::vector<std::filesystem::path>{dir / "cube.obj", dir / "cube.mtl"}));
  EXPECT_TRUE(std::filesystem::exists(dir / "cube.mtl"));
  Mesh untextured = m;
  untextured.texture_path.clear();  // UVs but no texture: no MTL
  EXPECT_EQ(write_mesh(dir / "plain.obj", untextured),
            (std::vector<std::filesystem::path>{dir / "plain.obj"}));
  EXPECT_FALSE(std::filesystem::exists(dir / "plain.mtl"));
  EXPECT_EQ(write_mesh(dir / "cube.ply", m), (std::vector<std::filesystem::path>{dir / "cube.ply"}));
  const Mesh r = read_mesh(dir / "cube.obj");
  EXPECT_EQ(r.positions, m.positions);
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_EQ(r.uvs, m.uvs);
  EXPECT_EQ(r.uv_faces, m.uv_faces);
  EXPECT_EQ(r.texture_path, m.texture_path);
  const TopologyReport t = analyze_topology(r);
  EXPECT_EQ(t.components, 1u);
  EXPECT_TRUE(t.closed());
}

TEST(Obj, RoundTripIsExactForDoubles) {
  test::TempDir dir;
  Mesh m = test::icosphere(2, 1.0 / 3.0);  // values that are not floats
  write_mesh(dir / "s.obj", m);
  const Mesh r = read_mesh(dir / "s.obj");
  EXPECT_EQ(r.positions, m.positions);
  EXPECT_EQ(r.faces, m.faces);
}

TEST(Obj, ResolutionWritesTheDecimalsItNeedsAndNoMore) {
  test::TempDir dir;
  Mesh m = test::cube(1.0, true);
  m.positions[0] = Vec3(1.23456789, -0.0001, 1000.5);
  m.uvs[0] = Vec2(0.123456789, 0.5);
  WriteOptions o;
  o.position_resolution = 0.004;  // 0.5e-2 > 0.004 > 0.5e-3: three decimals
  o.uv_resolution = 0.01;         // two
  const std::string text = format_mesh(dir / "r.obj", m, o)[0].bytes;
  EXPECT_NE(text.find("\nv 1.235 0 1000.5\n"), std::string::npos) << text.substr(0, 200);
  EXPECT_NE(text.find("\nvt 0.12 0.5\n"), std::string::npos) << text.substr(0, 400);
  write_mesh(dir / "r.obj", m, o);
  const Mesh r = read_mesh(dir / "r.obj");
  ASSERT_EQ(r.positions.size(), m.positions.size());
  for (std::size_t v = 0; v < m.positions.size(); ++v)
    EXPECT_LE((r.positions[v] - m.positions[v]).cwiseAbs().maxCoeff(), o.position_resolution) << v;
  EXPECT_EQ(r.faces, m.faces);
  // OFF rounds the same way; 0 (the default) stays exact.
  EXPECT_NE(format_mesh(dir / "r.off", m, o)[0].bytes.find("\n1.235 0 1000.5\n"), std::string::npos);
  EXPECT_NE(format_mesh(dir / "e.obj", m)[0].bytes.find("\nv 1.23456789 "), std::string::npos);
}

TEST(Obj, VertexColours) {
  test::TempDir dir;
  const Mesh m = read_mesh(dir.write("c.obj", "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nf 1 2 3\n"));
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[0], (Rgb{255, 0, 0}));
  EXPECT_EQ(m.colors[2], (Rgb{0, 0, 255}));
}

TEST(Obj, BadInput) {
  test::TempDir dir;
  expect_read_error(dir / "missing.obj", {"missing.obj", "no such file"});
  expect_read_error(dir.write("empty.obj", ""), {"empty.obj", "no vertices"});
  expect_read_error(dir.write("nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), {"nofaces.obj", "no faces"});
  expect_read_error(dir.write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
                    {"range.obj", "line 4", "vertex index 4 out of range"});
  expect_read_error(dir.write("neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -7\n"),
                    {"neg.obj", "line 4", "-7"});
  expect_read_error(dir.write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), {"zero.obj", "line 4"});
  expect_read_error(dir.write("two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n"), {"two.obj", "line 3", "2 vertices"});
  expect_read_error(dir.write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"),
                    {"nan.obj", "line 2", "non-finite"});
  expect_read_error(dir.write("inf.obj", "v 0 0 0\nv 1 1e999 0\nv 0 1 0\nf 1 2 3\n"), {"inf.obj", "line 2"});
  expect_read_error(dir.write("text.obj", "v 0 zero 0\n"), {"text.obj", "line 1", "expected a number"});
  expect_read_error(dir.write("short.obj", "v 0 0\n"), {"short.obj", "line 1", "2 coordinates"});
  expect_read_error(dir.write("mixed.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 2 3\n"),
                    {"mixed.obj", "line 6", "texture indices"});
  expect_read_error(dir.write("corner.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2x 3\n"),
                    {"corner.obj", "line 4"});
}

TEST(Io, UnknownExtensionAndDirectory) {
  test::TempDir dir;
  try {
    (void)read_mesh(dir.write("mesh.stl", "solid"));
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.stl"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("unknown mesh format"), std::string::npos);
  }
  std::filesystem::create_directories(dir / "d.obj");
  EXPECT_THROW((void)read_mesh(dir / "d.obj"), IoError);
  EXPECT_THROW(write_mesh(dir / "out.stl", test::cube()), IoError);
  EXPECT_THROW(check_writable_mesh_path(dir / "out.stl"), IoError);
  EXPECT_NO_THROW(check_writable_mesh_path(dir / "OUT.PLY"));
  EXPECT_TRUE(is_mesh_file("a/B.DRC"));
  EXPECT_FALSE(is_mesh_file("a/b.mtl"));
}

TEST(Io, FailedWriteLeavesNoPartialFile) {
  test::TempDir dir;
  EXPECT_THROW(write_mesh(dir / "no/such/folder/x.obj", test::cube()), IoError);
  EXPECT_FALSE(std::filesystem::exists(dir / "no"));
}

TEST(Io, DropsFacesThatRepeatAVertex) {
  test::TempDir dir;
  const Mesh m = read_mesh(dir.write("d.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 1 2\n"));
  EXPECT_EQ(m.faces.size(), 1u);
}

}  // namespace
}  // namespace tempomesh
