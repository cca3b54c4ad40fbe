#include "tempomesh/io/gltf.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/core/topology.h"
#include "tempomesh/io/image.h"
#include "tempomesh/io/io.h"
#include "tempomesh/io/sequence.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>

namespace tempomesh {
namespace {

using nlohmann::json;

/// Writes a small animated glTF: a strip of two quads skinned to two joints
/// (clip "bend": joint 1 turns 90 degrees about Z over one second), with a UV
/// seam at vertex 0, and a separate triangle with one morph target
/// (clip "morph": weight 0 -> 1, moving it by +1 in z).
std::filesystem::path write_test_gltf(const test::TempDir& dir) {
  std::string bin;
  json views = json::array(), accessors = json::array();
  auto add = [&](const auto& values, int component, const char* type, int count) {
    const std::size_t offset = bin.size();
    for (auto v : values) bin.append(reinterpret_cast<const char*>(&v), sizeof v);
    while (bin.size() % 4) bin.push_back('\0');
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bin.size() - offset}});
    accessors.push_back(
        {{"bufferView", views.size() - 1}, {"componentType", component}, {"type", type}, {"count", count}});
    return static_cast<int>(accessors.size() - 1);
  };
  const std::vector<float> pos = {-0.5f, 0,     0, 0.5f, 0,    0, -0.5f, 1,     0, 0.5f, 1,
                                  0,     -0.5f, 2, 0,    0.5f, 2, 0,     -0.5f, 0, 0};
  std::vector<float> uv;
  for (int i = 0; i < 6; ++i) {
    uv.push_back(pos[3 * i] + 0.5f);
    uv.push_back(pos[3 * i + 1] / 2.0f);
  }
  uv.push_back(0.9f);
  uv.push_back(0.9f);
  const std::vector<std::uint16_t> joints = {0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1,
                                             0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
  const std::vector<float> weights = {1, 0, 0, 0, 1, 0, 0, 0, 0.5f, 0.5f, 0, 0, 0.5f, 0.5f,
                                      0, 0, 1, 0, 0, 0, 1, 0, 0,    0,    1, 0, 0,    0};
  const std::vector<std::uint16_t> indices = {6, 1, 3, 0, 3, 2, 2, 3, 5, 2, 5, 4};
  const std::vector<float> ibm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0,  0, 1,
                                  1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1};
  const std::vector<float> times = {0.0f, 1.0f};
  const float h = static_cast<float>(std::sqrt(0.5));
  const std::vector<float> rotations = {0, 0, 0, 1, 0, 0, h, h};
  const std::vector<float> tri = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<float> delta = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  const std::vector<float> morph_weights = {0.0f, 1.0f};
  const int a_pos = add(pos, 5126, "VEC3", 7);
  const int a_uv = add(uv, 5126, "VEC2", 7);
  const int a_joints = add(joints, 5123, "VEC4", 7);
  const int a_weights = add(weights, 5126, "VEC4", 7);
  const int a_idx = add(indices, 5123, "SCALAR", 12);
  const int a_ibm = add(ibm, 5126, "MAT4", 2);
  const int a_times = add(times, 5126, "SCALAR", 2);
  const int a_rot = add(rotations, 5126, "VEC4", 2);
  const int a_tri = add(tri, 5126, "VEC3", 3);
  const int a_delta = add(delta, 5126, "VEC3", 3);
  const int a_mw = add(morph_weights, 5126, "SCALAR", 2);
  accessors[a_times]["min"] = {0.0};
  accessors[a_times]["max"] = {1.0};
  // Accessor numbers follow the order of the add() calls above.
  json gltf = json::parse(R"({
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0, 2, 3]}],
    "nodes": [
      {"name": "root", "children": [1]},
      {"name": "tip", "translation": [0, 1, 0]},
      {"name": "strip", "mesh": 0, "skin": 0},
      {"name": "blob", "mesh": 1, "translation": [10, 0, 0]}],
    "skins": [{"joints": [0, 1], "inverseBindMatrices": 5}],
    "meshes": [
      {"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1, "JOINTS_0": 2, "WEIGHTS_0": 3}, "indices": 4}]},
      {"primitives": [{"attributes": {"POSITION": 8}, "targets": [{"POSITION": 9}]}], "weights": [0.0]}],
    "animations": [
      {"name": "bend", "samplers": [{"input": 6, "output": 7, "interpolation": "LINEAR"}],
       "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]},
      {"name": "morph", "samplers": [{"input": 6, "output": 10}],
       "channels": [{"sampler": 0, "target": {"node": 3, "path": "weights"}}]}]
  })");
  EXPECT_EQ(a_pos + a_uv + a_joints + a_weights + a_idx + a_ibm + a_rot + a_tri + a_delta + a_mw,
            0 + 1 + 2 + 3 + 4 + 5 + 7 + 8 + 9 + 10);
  gltf["buffers"] = json::array({{{"uri", "test.bin"}, {"byteLength", bin.size()}}});
  gltf["bufferViews"] = views;
  gltf["accessors"] = accessors;
  dir.write("test.bin", bin);
  return dir.write("test.gltf", gltf.dump());
}

void expect_near(const Vec3& a, const Vec3& b, double tol = 1e-6) {
  EXPECT_LT((a - b).norm(), tol) << a.transpose() << " vs " << b.transpose();
}

TEST(Gltf, StaticSceneIsWeldedAcrossUvSeams) {
  test::TempDir dir;
  const Mesh m = read_mesh(write_test_gltf(dir));
  EXPECT_EQ(m.positions.size(), 9u);  // 7 strip vertices welded to 6, plus the triangle
  EXPECT_EQ(m.faces.size(), 5u);
  EXPECT_EQ(m.uvs.size(), 10u);
  expect_near(m.positions[6], Vec3(10, 0, 0));  // node translation applied
  EXPECT_NEAR(m.uvs[6].y(), 0.1, 1e-6);         // glTF v flipped to OBJ convention
  const TopologyReport t = analyze_topology(m);
  EXPECT_EQ(t.components, 2u);
  EXPECT_EQ(t.uv_seam_edges, 1u);  // edge (0, 3): its faces give vertex 0 different UVs
}

TEST(Gltf, SkinningFollowsTheJoint) {
  test::TempDir dir;
  GltfAnimationOptions o;
  o.clip = "bend";
  o.fps = 30;
  const GltfAnimation anim(write_test_gltf(dir), o);
  ASSERT_EQ(anim.clips().size(), 2u);
  EXPECT_EQ(anim.clips()[0].name, "bend");
  EXPECT_DOUBLE_EQ(anim.clips()[0].duration, 1.0);
  EXPECT_EQ(anim.frame_count(), 31u);
  const Mesh f0 = anim.frame(0);
  const Mesh f30 = anim.frame(30);
  ASSERT_EQ(f0.positions.size(), f30.positions.size());
  EXPECT_EQ(f0.faces, f30.faces);  // fixed connectivity: index = ground truth
  expect_near(f0.positions[5], Vec3(0.5, 2, 0));
  expect_near(f30.positions[0], Vec3(-0.5, 0, 0));          // on joint 0
  expect_near(f30.positions[5], Vec3(-1.0, 1.5, 0), 1e-5);  // on joint 1, turned 90 degrees
  expect_near(f30.positions[4], Vec3(-1.0, 0.5, 0), 1e-5);
  // Half weights at the middle row: mean of the two joints' transforms.
  expect_near(f30.positions[3], Vec3(0.5 * (0.5 + 0.0), 0.5 * (1 + 1.5), 0), 1e-5);
  // Halfway, the rotation is 45 degrees (slerp).
  const Mesh f15 = anim.frame(15);
  const double c = std::cos(M_PI / 4), s = std::sin(M_PI / 4);
  expect_near(f15.positions[5], Vec3(0.5 * c - 1 * s, 1 + 0.5 * s + 1 * c, 0), 1e-5);
}

TEST(Gltf, MorphTargetWeights) {
  test::TempDir dir;
  GltfAnimationOptions o;
  o.clip = "1";
  const GltfAnimation anim(write_test_gltf(dir), o);
  EXPECT_EQ(anim.clip_index(), 1);
  expect_near(anim.frame(0).positions[7], Vec3(11, 0, 0));
  expect_near(anim.frame(30).positions[7], Vec3(11, 0, 1), 1e-5);
  expect_near(anim.frame(15).positions[7], Vec3(11, 0, 0.5), 1e-5);
}

TEST(Gltf, SequenceOfABakedClip) {
  test::TempDir dir;
  SequenceOptions o;
  o.gltf.fps = 10;
  const Sequence seq = Sequence::open(write_test_gltf(dir).string(), o);
  EXPECT_EQ(seq.kind(), "gltf clip");
  EXPECT_EQ(seq.size(), 11u);
  EXPECT_EQ(seq.fps(), 10.0);
  EXPECT_EQ(seq.frame_name(3), "test.gltf#bend@3");
  EXPECT_EQ(seq.load(10).positions.size(), 9u);
}

/// Base64 of `bytes` (RFC 4648, padded).
std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const auto b = [&](std::size_t k) {
      return k < bytes.size() ? static_cast<unsigned char>(bytes[k]) : 0u;
    };
    const unsigned v = (b(i) << 16) | (b(i + 1) << 8) | b(i + 2);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? table[v & 63] : '=';
  }
  return out;
}

/// A textured triangle whose base-colour image is `image` (a data: URI, a
/// bufferView of the buffer, or an external file).
std::filesystem::path write_textured_gltf(const test::TempDir& dir, const std::string& png,
                                          const std::string& how) {
  std::string bin;
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, uv[6] = {0, 0, 1, 0, 0, 1};
  bin.append(reinterpret_cast<const char*>(pos), sizeof pos);
  bin.append(reinterpret_cast<const char*>(uv), sizeof uv);
  const std::size_t image_offset = bin.size();
  if (how == "bufferView") bin += png;
  while (bin.size() % 4) bin.push_back('\0');
  json gltf = json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    "textures": [{"source": 0}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
      {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}]
  })");
  json views = json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
                            {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 24}}});
  if (how == "bufferView") {
    views.push_back({{"buffer", 0}, {"byteOffset", image_offset}, {"byteLength", png.size()}});
    gltf["images"] = json::array({{{"bufferView", 2}, {"mimeType", "image/png"}}});
  } else if (how == "data") {
    gltf["images"] = json::array({{{"uri", "data:image/png;base64," + base64(png)}}});
  } else {
    dir.write("albedo.png", png);
    gltf["images"] = json::array({{{"uri", "albedo.png"}}});
  }
  gltf["bufferViews"] = views;
  gltf["buffers"] = json::array({{{"uri", "tri.bin"}, {"byteLength", bin.size()}}});
  dir.write("tri.bin", bin);
  return dir.write("tri_" + how + ".gltf", gltf.dump());
}

TEST(Gltf, EmbeddedAndExternalImagesAreTheTexture) {
  test::TempDir dir;
  Image im(6, 4);
  im.set(5, 3, {10, 200, 30});
  const std::string png = encode_png(im);
  for (const std::string how : {"data", "bufferView", "file"}) {
    const Mesh m = read_mesh(write_textured_gltf(dir, png, how));
    ASSERT_TRUE(m.has_texture()) << how;
    EXPECT_EQ(m.texture_data != nullptr, how != "file") << how;
    EXPECT_EQ(m.texture_path.empty(), how != "file") << how;
    const Image t = load_texture(m, "tri.gltf");
    EXPECT_EQ(t.width, 6);
    EXPECT_EQ(t.height, 4);
    EXPECT_EQ(t.at(5, 3), (Rgb{10, 200, 30})) << how;
  }
  // A damaged embedded image: a one-line error naming it, when the texture is needed.
  const Mesh bad = read_mesh(write_textured_gltf(dir, "not a png", "data"));
  try {
    (void)load_texture(bad, "tri.gltf");
    FAIL() << "decoded a damaged embedded image";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("tri.gltf (embedded image)"), std::string::npos) << e.what();
  }
  // --textures replaces an embedded image.
  SequenceOptions so;
  const std::filesystem::path other = dir.write("texdir/0.png", png);
  so.textures = other.parent_path().string();
  const Sequence seq = Sequence::open(write_textured_gltf(dir, png, "data").string(), so);
  const Mesh replaced = seq.load(0);
  EXPECT_EQ(replaced.texture_path, other.string());
  EXPECT_EQ(replaced.texture_data, nullptr);
}

TEST(Gltf, BadInput) {
  test::TempDir dir;
  const auto path = write_test_gltf(dir);
  GltfAnimationOptions o;
  o.clip = "dance";
  try {
    GltfAnimation a(path, o);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("dance"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("bend, morph"), std::string::npos);
  }
  EXPECT_THROW((void)read_mesh(dir.write("broken.gltf", "{ not json")), IoError);
  EXPECT_THROW((void)read_mesh(dir.write("broken.glb", "glTF\x02\0\0\0garbage")), IoError);
  std::filesystem::remove(dir / "test.bin");
  EXPECT_THROW((void)read_mesh(path), IoError);
}

}  // namespace
}  // namespace tempomesh
