#include "tempomesh/io/glb_export.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/io/gltf.h"
#include "tempomesh/io/image.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#ifdef TEMPOMESH_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

namespace tempomesh {
namespace {

using nlohmann::json;

/// The JSON and binary chunks of a .glb, after checking its header and chunk layout.
struct Glb {
  json doc;
  std::string bin;
};

Glb parse(const std::string& bytes) {
  auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  Glb g;
  EXPECT_GE(bytes.size(), 28U);
  EXPECT_EQ(u32(0), 0x46546C67U);
  EXPECT_EQ(u32(4), 2U);
  EXPECT_EQ(u32(8), bytes.size());
  const std::uint32_t json_size = u32(12);
  EXPECT_EQ(json_size % 4, 0U);
  EXPECT_EQ(u32(16), 0x4E4F534AU);
  g.doc = json::parse(bytes.substr(20, json_size));
  const std::size_t bin_at = 20 + json_size;
  const std::uint32_t bin_size = u32(bin_at);
  EXPECT_EQ(bin_size % 4, 0U);
  EXPECT_EQ(u32(bin_at + 4), 0x004E4942U);
  EXPECT_EQ(bin_at + 8 + bin_size, bytes.size());
  g.bin = bytes.substr(bin_at + 8, bin_size);
  return g;
}

GlbImage png_picture(std::uint8_t shade) {
  Image im(4, 4);
  for (auto& c : im.rgb) c = shade;
  return {std::make_shared<const std::string>(encode_png(im)), "image/png"};
}

/// A textured cube (UV seams: 24 glTF vertices for 8 positions) whose frame k is
/// stretched along x by 1 + 0.1 k and moved up by 0.05 k.
GlbGroup moving_cube(std::size_t frames, double size = 100.0) {
  GlbGroup g;
  g.mesh = test::cube(size, true);
  for (std::size_t k = 0; k < frames; ++k) {
    std::vector<Vec3> p = g.mesh.positions;
    for (Vec3& v : p) {
      v.x() *= 1.0 + 0.1 * static_cast<double>(k);
      v.y() += 0.05 * size * static_cast<double>(k);
    }
    g.frames.push_back(std::move(p));
    g.frame_numbers.push_back(10 + k);
  }
  g.pictures.push_back(png_picture(90));
  return g;
}

/// Corner c of face f of `baked` (the reader's mesh of the file) against the
/// input frame: the largest distance over every corner, in input units.
double corner_error(const Mesh& baked, std::size_t face_offset, const Mesh& input,
                    const std::vector<Vec3>& frame, double metres_per_unit) {
  double worst = 0;
  for (std::size_t f = 0; f < input.faces.size(); ++f)
    for (std::size_t c = 0; c < 3; ++c) {
      const Vec3 got = baked.positions[baked.faces[face_offset + f][c]] / metres_per_unit;
      worst = std::max(worst, (got - frame[input.faces[f][c]]).norm());
    }
  return worst;
}

TEST(GlbExport, MorphTargetsPlayBackEveryFrameWithinTheQuantizationStep) {
  const test::TempDir dir;
  const GlbGroup group = moving_cube(5);
  GlbOptions o;
  o.metres_per_unit = 0.001;  // millimetres
  const GlbResult r = encode_glb({group}, o);
  EXPECT_EQ(r.groups, 1U);
  EXPECT_EQ(r.frames, 5U);
  EXPECT_EQ(r.vertices, 24U);  // split at the cube's UV seams
  EXPECT_EQ(r.morph_targets, 4U);
  EXPECT_NEAR(r.animation_seconds, 5.0 / 30.0, 1e-12);
  // The grid: the box over every frame (x to 140, y to 120), 65535 steps of its longest side.
  const double step = 140.0 / 65535.0;
  EXPECT_GT(r.max_position_error, 0.0);
  EXPECT_LE(r.max_position_error, std::sqrt(3.0) / 2 * step + 1e-9);

  const Glb glb = parse(r.bytes);
  EXPECT_EQ(glb.doc["extensionsRequired"], json::array({"KHR_mesh_quantization"}));
  const json& prim = glb.doc["meshes"][0]["primitives"][0];
  EXPECT_EQ(prim["targets"].size(), 4U);
  EXPECT_EQ(glb.doc["accessors"][prim["attributes"]["POSITION"].get<int>()]["componentType"], 5123);
  EXPECT_EQ(glb.doc["accessors"][prim["targets"][0]["POSITION"].get<int>()]["componentType"], 5122);
  EXPECT_EQ(glb.doc["accessors"][prim["attributes"]["TEXCOORD_0"].get<int>()]["normalized"], true);
  EXPECT_EQ(glb.doc["meshes"][0]["extras"]["targetNames"][0], "frame 00011");
  EXPECT_EQ(glb.doc["animations"][0]["samplers"][0]["interpolation"], "STEP");
  EXPECT_TRUE(glb.doc["materials"][0]["extensions"].contains("KHR_materials_unlit"));

  // Read back by the glTF reader (which bakes morph targets and node transforms):
  // frame k at k / 30 s is input frame k, within the step.
  const auto path = dir / "cube.glb";
  dir.write("cube.glb", r.bytes);
  GltfAnimationOptions ro;
  ro.weld_positions = false;
  const GltfAnimation anim(path, ro);
  ASSERT_GE(anim.frame_count(), 5U);
  for (std::size_t k = 0; k < 5; ++k) {
    const Mesh baked = anim.frame(k);
    ASSERT_EQ(baked.faces.size(), group.mesh.faces.size());
    EXPECT_LE(corner_error(baked, 0, group.mesh, group.frames[k], 0.001), std::sqrt(3.0) / 2 * step + 1e-6)
        << "frame " << k;
    // UVs come back as they went in (v up), to 16 bits.
    for (std::size_t f = 0; f < group.mesh.faces.size(); ++f)
      for (std::size_t c = 0; c < 3; ++c)
        EXPECT_LE((baked.uvs[baked.uv_faces[f][c]] - group.mesh.uvs[group.mesh.uv_faces[f][c]]).norm(), 2e-5);
  }
}

TEST(GlbExport, FramesLayoutShowsOneMeshWithItsOwnTexturePerFrame) {
  const test::TempDir dir;
  GlbGroup group = moving_cube(3);
  group.pictures.clear();
  for (const int s : {50, 120, 200}) group.pictures.push_back(png_picture(static_cast<std::uint8_t>(s)));
  GlbOptions o;
  o.layout = GlbLayout::frames;
  o.metres_per_unit = 0.001;
  const GlbResult r = encode_glb({group}, o);
  EXPECT_EQ(r.morph_targets, 0U);
  EXPECT_EQ(r.images, 3U);
  const Glb glb = parse(r.bytes);
  EXPECT_EQ(glb.doc["meshes"].size(), 3U);
  EXPECT_EQ(glb.doc["materials"].size(), 3U);
  EXPECT_TRUE(glb.doc["materials"][0]["extensions"].contains("KHR_materials_unlit"));
  EXPECT_EQ(glb.doc["images"][2]["mimeType"], "image/png");
  // Indices and UVs are shared: the three meshes differ in POSITION only.
  const json& m = glb.doc["meshes"];
  EXPECT_EQ(m[0]["primitives"][0]["indices"], m[2]["primitives"][0]["indices"]);
  EXPECT_FALSE(glb.doc["nodes"][2].contains("scale"));  // frame 0 shown at rest, the others hidden
  EXPECT_EQ(glb.doc["nodes"][3]["scale"], json::array({0.0, 0.0, 0.0}));
  EXPECT_EQ(m[0]["primitives"][0]["attributes"]["TEXCOORD_0"],
            m[2]["primitives"][0]["attributes"]["TEXCOORD_0"]);
  EXPECT_NE(m[0]["primitives"][0]["attributes"]["POSITION"], m[2]["primitives"][0]["attributes"]["POSITION"]);

  dir.write("frames.glb", r.bytes);
  const std::size_t nf = group.mesh.faces.size();
  const double step = 140.0 / 65535.0;
  // Read back welded (the reader's default: the meshes hidden at rest stay apart) and not.
  for (const bool weld : {true, false}) {
    GltfAnimationOptions ro;
    ro.weld_positions = weld;
    const GltfAnimation anim(dir / "frames.glb", ro);
    for (std::size_t k = 0; k < 3; ++k) {
      const Mesh baked = anim.frame(k);
      ASSERT_EQ(baked.faces.size(), 3 * nf);  // every frame's mesh, the hidden ones scaled to a point
      for (std::size_t j = 0; j < 3; ++j) {
        if (j == k) {
          EXPECT_LE(corner_error(baked, j * nf, group.mesh, group.frames[k], 0.001),
                    std::sqrt(3.0) / 2 * step + 1e-6);
          continue;
        }
        const Vec3 first = baked.positions[baked.faces[j * nf][0]];  // hidden: one point
        for (std::size_t f = 0; f < nf; ++f)
          for (std::size_t c = 0; c < 3; ++c)
            EXPECT_EQ(baked.positions[baked.faces[j * nf + f][c]], first)
                << "frame " << k << " shows mesh " << j;
      }
    }
  }
}

TEST(GlbExport, GroupsFollowOneAnotherOnOneTimeline) {
  const test::TempDir dir;
  GlbGroup a = moving_cube(2);
  GlbGroup b = moving_cube(3, 50.0);
  b.frame_numbers = {12, 13, 14};
  b.mesh.uvs.clear();
  b.mesh.uv_faces.clear();
  GlbOptions o;
  o.quantize = false;  // floats: the frames come back to float precision
  const GlbResult r = encode_glb({a, b}, o);
  EXPECT_NEAR(r.animation_seconds, 5.0 / 30.0, 1e-12);
  EXPECT_LE(r.max_position_error, 1e-4);
  const Glb glb = parse(r.bytes);
  EXPECT_FALSE(glb.doc.contains("extensionsRequired"));
  EXPECT_EQ(glb.doc["scenes"][0]["nodes"].size(), 2U);
  EXPECT_EQ(glb.doc["nodes"][0]["name"], "frames 00010-00011");
  EXPECT_EQ(glb.doc["nodes"][2]["name"], "frames 00012-00014");
  EXPECT_EQ(glb.doc["nodes"][2]["extras"]["first_frame"], 12);

  dir.write("two.glb", r.bytes);
  GltfAnimationOptions ro;
  ro.weld_positions = false;
  const GltfAnimation anim(dir / "two.glb", ro);
  const std::size_t na = a.mesh.faces.size();
  for (std::size_t k = 0; k < 5; ++k) {
    const Mesh baked = anim.frame(k);
    ASSERT_EQ(baked.faces.size(), na + b.mesh.faces.size());
    const bool first = k < 2;
    const GlbGroup& shown = first ? a : b;
    EXPECT_LE(corner_error(baked, first ? 0 : na, shown.mesh, shown.frames[first ? k : k - 2], 1.0), 1e-4)
        << "frame " << k;
    // The other group is hidden (scaled to its node's origin).
    const std::size_t hidden = first ? na : 0;
    EXPECT_EQ(baked.positions[baked.faces[hidden][0]], baked.positions[baked.faces[hidden + 5][1]]);
  }
}

TEST(GlbExport, FewerBitsMakeACoarserGridAndByteOffsets) {
  const test::TempDir dir;
  GlbGroup group = moving_cube(3, 1.0);  // small motion: 0.05 of the box per frame
  for (std::size_t k = 0; k < 3; ++k)
    for (Vec3& p : group.frames[k])
      p.x() = p.x() / (1.0 + 0.1 * static_cast<double>(k)) + 0.001 * static_cast<double>(k);
  group.mesh.uvs[0] = Vec2(-1e-4, 1.0 + 1e-4);  // strays out by less than the slack: clamped, still 16-bit
  GlbOptions o;
  o.position_bits = 10;
  const GlbResult r = encode_glb({group}, o);
  const double step = 1.1 / 1023.0;  // the box's longest side: y, 1 + 2 * 0.05
  EXPECT_LE(r.max_position_error, std::sqrt(3.0) / 2 * step + 1e-9);
  EXPECT_GT(r.max_position_error, std::sqrt(3.0) / 2 * 1.1 / 65535.0);
  const Glb glb = parse(r.bytes);
  const json& prim = glb.doc["meshes"][0]["primitives"][0];
  const json& target = glb.doc["accessors"][prim["targets"][1]["POSITION"].get<int>()];
  EXPECT_EQ(target["componentType"], 5120);  // bytes: the offsets are at most 0.1 / step = 93 steps
  EXPECT_EQ(glb.doc["bufferViews"][target["bufferView"].get<int>()]["byteStride"], 4);
  EXPECT_EQ(glb.doc["accessors"][prim["attributes"]["TEXCOORD_0"].get<int>()]["componentType"], 5123);
  dir.write("coarse.glb", r.bytes);
  GltfAnimationOptions ro;
  ro.weld_positions = false;
  const GltfAnimation anim(dir / "coarse.glb", ro);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_LE(corner_error(anim.frame(k), 0, group.mesh, group.frames[k], 1.0),
              std::sqrt(3.0) / 2 * step + 1e-6);
  // Further out, the UVs are floats.
  group.mesh.uvs[0] = Vec2(-0.01, 0.5);
  const Glb far = parse(encode_glb({group}, o).bytes);
  EXPECT_EQ(far.doc["accessors"][far.doc["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"].get<int>()]
                   ["componentType"],
            5126);
}

TEST(GlbExport, AnUntexturedGroupHasNoUvsAndALitMaterial) {
  GlbGroup group = moving_cube(2);
  group.pictures.clear();
  const GlbResult r = encode_glb({group});
  EXPECT_EQ(r.vertices, 8U);  // not split at the UV seams
  const Glb glb = parse(r.bytes);
  EXPECT_FALSE(glb.doc["meshes"][0]["primitives"][0]["attributes"].contains("TEXCOORD_0"));
  EXPECT_FALSE(glb.doc["materials"][0].contains("extensions"));
  EXPECT_FALSE(glb.doc.contains("images"));
}

TEST(GlbExport, OneFrameIsAStaticMesh) {
  const GlbResult r = encode_glb({moving_cube(1)});
  const Glb glb = parse(r.bytes);
  EXPECT_FALSE(glb.doc.contains("animations"));
  EXPECT_FALSE(glb.doc["meshes"][0]["primitives"][0].contains("targets"));
  EXPECT_EQ(glb.doc["nodes"][0]["name"], "frame 00010");
}

TEST(GlbExport, RefusesWhatItCannotWrite) {
  EXPECT_THROW((void)encode_glb({}), MeshError);
  GlbGroup none = moving_cube(2);
  none.frames.clear();
  EXPECT_THROW((void)encode_glb({none}), MeshError);
  GlbGroup uneven = moving_cube(2);
  uneven.frames[1].pop_back();
  EXPECT_THROW((void)encode_glb({uneven}), MeshError);
  GlbGroup nan = moving_cube(2);
  nan.frames[1][3].y() = std::nan("");
  EXPECT_THROW((void)encode_glb({nan}), MeshError);
  GlbGroup pictures = moving_cube(2);
  pictures.pictures = {png_picture(1), png_picture(2)};
  EXPECT_THROW((void)encode_glb({pictures}), MeshError);  // the morph layout has one texture per group
  pictures.pictures = {{std::make_shared<const std::string>("GIF89a"), "image/gif"}};
  EXPECT_THROW((void)encode_glb({pictures}), MeshError);
  GlbOptions bad_fps;
  bad_fps.fps = 0;
  EXPECT_THROW((void)encode_glb({moving_cube(2)}, bad_fps), MeshError);
  GlbOptions bad_bits;
  bad_bits.position_bits = 17;
  EXPECT_THROW((void)encode_glb({moving_cube(2)}, bad_bits), MeshError);
  GlbOptions meshopt;
  meshopt.meshopt = true;
  if (!glb_meshopt_available()) {
    EXPECT_THROW((void)encode_glb({moving_cube(2)}, meshopt), MeshError);
  }
}

#ifdef TEMPOMESH_HAVE_MESHOPT
/// A bufferView's bytes: as they are, or decoded from EXT_meshopt_compression.
std::string view_bytes(const Glb& glb, std::size_t index) {
  const json& v = glb.doc["bufferViews"][index];
  if (!v.contains("extensions"))
    return glb.bin.substr(v["byteOffset"].get<std::size_t>(), v["byteLength"].get<std::size_t>());
  const json& e = v["extensions"]["EXT_meshopt_compression"];
  const auto count = e["count"].get<std::size_t>();
  const auto stride = e["byteStride"].get<std::size_t>();
  const std::string src =
      glb.bin.substr(e["byteOffset"].get<std::size_t>(), e["byteLength"].get<std::size_t>());
  std::string out(count * stride, '\0');
  const auto* data = reinterpret_cast<const unsigned char*>(src.data());
  const int rc = e["mode"] == "TRIANGLES"
                     ? meshopt_decodeIndexBuffer(out.data(), count, stride, data, src.size())
                     : meshopt_decodeVertexBuffer(out.data(), count, stride, data, src.size());
  EXPECT_EQ(rc, 0) << "view " << index;
  return out.substr(0, v["byteLength"].get<std::size_t>());
}

/// Every triangle of mesh 0 as the bytes of its corners' attributes (position, each
/// morph target, UV), sorted: what a viewer draws, whatever the order of triangles and vertices.
std::vector<std::string> triangles(const Glb& glb) {
  const json& prim = glb.doc["meshes"][0]["primitives"][0];
  auto accessor = [&](int a) {
    const json& acc = glb.doc["accessors"][a];
    const json& view = glb.doc["bufferViews"][acc["bufferView"].get<std::size_t>()];
    const std::size_t size = acc["componentType"] == 5123 && acc["type"] == "SCALAR" ? 2
                             : acc["componentType"] == 5125                          ? 4
                                                                                     : 0;
    const std::size_t stride = view.contains("byteStride") ? view["byteStride"].get<std::size_t>() : size;
    return std::make_pair(view_bytes(glb, acc["bufferView"].get<std::size_t>()), stride);
  };
  std::vector<std::pair<std::string, std::size_t>> attributes = {accessor(prim["attributes"]["POSITION"]),
                                                                 accessor(prim["attributes"]["TEXCOORD_0"])};
  for (const json& t : prim["targets"]) attributes.push_back(accessor(t["POSITION"]));
  const auto [indices, index_size] = accessor(prim["indices"]);
  std::vector<std::string> out;
  for (std::size_t i = 0; i + 3 * index_size <= indices.size(); i += 3 * index_size) {
    std::array<std::string, 3> corner;
    for (std::size_t c = 0; c < 3; ++c) {
      std::uint32_t v = 0;
      std::memcpy(&v, indices.data() + i + c * index_size, index_size);
      for (const auto& [bytes, stride] : attributes) corner[c] += bytes.substr(v * stride, stride);
    }
    // The index codec may rotate a triangle (same winding): start at its smallest corner.
    const std::size_t r =
        static_cast<std::size_t>(std::min_element(corner.begin(), corner.end()) - corner.begin());
    out.push_back(corner[r] + corner[(r + 1) % 3] + corner[(r + 2) % 3]);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(GlbExport, MeshoptDecodesToTheUncompressedFilesTriangles) {
  ASSERT_TRUE(glb_meshopt_available());
  const GlbGroup group = moving_cube(4);
  GlbOptions packed;
  packed.meshopt = true;
  const Glb a = parse(encode_glb({group}).bytes);
  const Glb b = parse(encode_glb({group}, packed).bytes);
  EXPECT_EQ(b.doc["extensionsRequired"], json::array({"KHR_mesh_quantization", "EXT_meshopt_compression"}));
  EXPECT_TRUE(b.doc["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"].get<bool>());
  std::size_t compressed = 0;
  for (const json& v : b.doc["bufferViews"]) {
    if (!v.contains("extensions")) continue;
    ++compressed;
    // The codec versions the extension specifies: 0xe1 for indices, 0xa0 for attributes.
    const json& e = v["extensions"]["EXT_meshopt_compression"];
    const auto first = static_cast<unsigned char>(b.bin[e["byteOffset"].get<std::size_t>()]);
    EXPECT_EQ(first, e["mode"] == "TRIANGLES" ? 0xe1 : 0xa0) << v.dump();
  }
  EXPECT_EQ(compressed, 6U);  // indices, UVs, the positions and 3 morph targets
  const auto ta = triangles(a), tb = triangles(b);
  EXPECT_EQ(ta.size(), group.mesh.faces.size());
  EXPECT_EQ(ta, tb);
}
#endif

}  // namespace
}  // namespace tempomesh
