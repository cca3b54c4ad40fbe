// The read side's writers (io/frame_writer.h, io/glb_writer.h): decoded frames as numbered
// OBJ/PLY files with their pictures and copied textures, or as glTF binaries, one per group or
// one for all; nothing in place until the caller commits.
#include "tempomesh/io/frame_writer.h"
#include "tempomesh/io/glb_writer.h"

#include "support/shapes.h"
#include "tempomesh/io/io.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

/// Frame `f` of a two-group "stream": a textured cube moved along x.
Mesh frame_mesh(std::size_t f) {
  Mesh m = test::cube(1.0, true);
  for (Vec3& p : m.positions) p.x() += 0.1 * static_cast<double>(f);
  return m;
}

TEST(FrameWriter, MeshFramesAreNumberedWithTheirPicturesAndCopiedTextures) {
  test::TempDir dir;
  const fs::path a = dir.write("a/skin.png", "\x89PNG a"), b = dir.write("b/skin.png", "\x89PNG b");
  const auto copies = texture_copies({a, b, a}, dir / "out");
  ASSERT_EQ(copies.size(), 2u);
  EXPECT_EQ(copies.at(a.string()), dir / "out/skin.png");
  EXPECT_EQ(copies.at(b.string()), dir / "out/skin_2.png");  // a clash of names
  {
    OutputSet outputs;
    MeshFramesWriter writer({dir / "out", FrameFormat::obj, true, copies}, outputs);
    writer.begin_group({0, 0, 2, 1e-3, "mm"});
    Image picture(4, 4);
    writer.frame(0, frame_mesh(0), &picture);
    Mesh named = frame_mesh(1);
    named.texture_path = b.string();
    writer.frame(1, named, nullptr);
    writer.finish();
    EXPECT_FALSE(fs::exists(dir / "out/00000.obj"));  // staged until committed
    outputs.commit();
  }
  EXPECT_EQ(test::read_text(dir / "out/skin_2.png"), "\x89PNG b");
  EXPECT_TRUE(
      texture_copies({dir / "out/skin.png"}, dir / "out").empty());  // already there: not copied onto itself
  EXPECT_NE(test::read_text(dir / "out/00000.mtl").find("00000.png"), std::string::npos);
  EXPECT_NE(test::read_text(dir / "out/00001.mtl").find("skin_2.png"), std::string::npos);
  const Mesh back = read_mesh(dir / "out/00001.obj");
  ASSERT_EQ(back.positions.size(), 8u);
  EXPECT_NEAR(back.positions[1].x(), frame_mesh(1).positions[1].x(), 1e-5);  // within a hundredth of 1e-3
  EXPECT_EQ(mesh_frame_files(dir / "out", 7, FrameFormat::obj, true),
            (std::vector<fs::path>{dir / "out/00007.obj", dir / "out/00007.mtl", dir / "out/00007.png"}));
  EXPECT_EQ(mesh_frame_files(dir / "out", 7, FrameFormat::ply, true),
            (std::vector<fs::path>{dir / "out/00007.ply"}));
}

TEST(FrameWriter, GlbFilesPerGroupOrOneForAll) {
  test::TempDir dir;
  const std::vector<FrameGroup> groups = {{0, 0, 3, 1e-3, "mm"}, {1, 3, 2, 1e-3, "mm"}};
  EXPECT_EQ(glb_group_files(dir / "g", groups, 1, 4, 2),
            (std::vector<fs::path>{dir / "g/00001.glb", dir / "g/00003.glb"}));
  for (const bool one : {false, true}) {
    OutputSet outputs;
    std::vector<std::string> warnings;
    GlbWriterOptions o;
    (one ? o.file : o.folder) = one ? dir / "all.glb" : dir / "g";
    o.units = "";
    GlbFramesWriter writer(o, outputs, warnings);
    for (const FrameGroup& g : groups) {
      writer.begin_group(g);
      for (std::size_t f = g.first_frame; f < g.first_frame + g.frames; ++f)
        writer.frame(f, frame_mesh(f), nullptr);
    }
    writer.finish();
    outputs.commit();
    EXPECT_EQ(writer.layout(), GlbLayout::morph);  // no texture track: morph targets
    ASSERT_EQ(writer.files().size(), one ? 1u : 2u);
    EXPECT_EQ(writer.files().back().result.frames, one ? 5u : 2u);
    EXPECT_EQ(writer.files().back().bytes, fs::file_size(writer.files().back().file));
    EXPECT_TRUE(warnings.empty());  // the stream's units (mm) are known
    const std::string glb = test::read_text(writer.files().front().file);
    std::uint32_t json_size = 0;
    std::memcpy(&json_size, glb.data() + 12, 4);
    const nlohmann::json doc = nlohmann::json::parse(glb.substr(20, json_size));
    // The first group's grid node: its box's longest side (1.2: the cube moved 0.2 along x) over
    // 65535 steps, in metres (the stream's millimetres).
    EXPECT_NEAR(doc["nodes"][1]["scale"][0].get<double>(), 1.2 / 65535 * 0.001, 1e-15);
  }
  EXPECT_TRUE(fs::exists(dir / "g/00000.glb"));
  EXPECT_TRUE(fs::exists(dir / "g/00003.glb"));
  EXPECT_EQ(metres_per_unit("cm"), 0.01);
  EXPECT_EQ(metres_per_unit("furlong"), 0.0);
}

}  // namespace
}  // namespace tempomesh
