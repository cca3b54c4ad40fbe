#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/io.h"

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <gtest/gtest.h>

namespace tempomesh {
namespace {

/// Encodes `m` (positions, and UVs when present) with libdraco at 16-bit quantization.
std::string encode_draco(const Mesh& m) {
  draco::TriangleSoupMeshBuilder b;
  b.Start(static_cast<int>(m.faces.size()));
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int tex =
      m.has_uvs() ? b.AddAttribute(draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32) : -1;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    float p[3][3], t[3][2];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) p[k][c] = static_cast<float>(m.positions[m.faces[f][k]][c]);
      if (tex >= 0)
        for (int c = 0; c < 2; ++c) t[k][c] = static_cast<float>(m.uvs[m.uv_faces[f][k]][c]);
    }
    const draco::FaceIndex fi(static_cast<std::uint32_t>(f));
    b.SetAttributeValuesForFace(pos, fi, p[0], p[1], p[2]);
    if (tex >= 0) b.SetAttributeValuesForFace(tex, fi, t[0], t[1], t[2]);
  }
  std::unique_ptr<draco::Mesh> dm = b.Finalize();
  draco::Encoder enc;
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 16);
  enc.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, 14);
  draco::EncoderBuffer out;
  const draco::Status s = enc.EncodeMeshToBuffer(*dm, &out);
  EXPECT_TRUE(s.ok()) << s.error_msg_string();
  return std::string(out.data(), out.size());
}

TEST(Draco, ReadsPositionsAndUvsOnTheirOwnIndices) {
  test::TempDir dir;
  const Mesh src = test::cube(2.0, true);
  const Mesh m = read_mesh(dir.write("c.drc", encode_draco(src)));
  EXPECT_EQ(m.positions.size(), 8u);
  EXPECT_EQ(m.faces.size(), 12u);
  EXPECT_EQ(m.uvs.size(), 24u);
  const TopologyReport t = analyze_topology(m);
  EXPECT_EQ(t.components, 1u);  // UV seams do not cut the surface
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(t.uv_charts, 6u);
  // Every decoded position is one of the cube's corners (to quantization).
  for (const Vec3& p : m.positions) {
    double best = 1e9;
    for (const Vec3& q : src.positions) best = std::min(best, (p - q).norm());
    EXPECT_LT(best, 1e-3);
  }
}

TEST(Draco, LargerMeshKeepsCounts) {
  test::TempDir dir;
  const Mesh src = test::icosphere(3, 100.0);
  const Mesh m = read_mesh(dir.write("s.drc", encode_draco(src)));
  EXPECT_EQ(m.positions.size(), src.positions.size());
  EXPECT_EQ(m.faces.size(), src.faces.size());
  EXPECT_FALSE(m.has_uvs());
}

TEST(Draco, BadInput) {
  test::TempDir dir;
  const std::string good = encode_draco(test::icosphere(2));
  for (const auto& [name, bytes] :
       std::vector<std::pair<std::string, std::string>>{{"garbage.drc", "this is not draco at all"},
                                                        {"empty.drc", ""},
                                                        {"header.drc", good.substr(0, 8)},
                                                        {"half.drc", good.substr(0, good.size() / 2)}}) {
    try {
      (void)read_mesh(dir.write(name, bytes));
      ADD_FAILURE() << name << " was accepted";
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace tempomesh
