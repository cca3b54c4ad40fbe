// The one source of decoded frames (pipeline/source.h): a stream and a package read through it
// give the same frames, with their pictures; ranges, every N-th frame, subdivision, damage,
// renditions, one frame alone, and an evaluation of a decoded stream.
#include "tempomesh/pipeline/source.h"

#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/pipeline/package.h"
#include "tempomesh/sample/sample.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

/// Every frame handed over: its mesh, its picture's texels, the groups announced.
struct Collect : FrameWriter {
  std::map<std::size_t, Mesh> meshes;
  std::map<std::size_t, std::vector<std::uint8_t>> pictures;
  std::vector<FrameGroup> groups;
  int finished = 0;
  void begin_group(const FrameGroup& g) override { groups.push_back(g); }
  void frame(std::size_t f, const Mesh& m, const Image* p) override {
    meshes[f] = m;
    if (p) pictures[f] = p->rgb;
  }
  void finish() override { ++finished; }
};

/// A textured sample (8 frames, two groups) as a stream and as a package of two renditions.
struct Inputs {
  test::TempDir dir;
  fs::path stream, package;
  Inputs() {
    SampleOptions so;
    so.frames = 8;
    so.target_faces = 3000;
    so.texture_size = 64;
    so.frame_textures = true;
    write_sample(dir / "s", so);
    const Sequence seq = Sequence::open((dir / "s/frames").string());
    EncodeOptions eo;
    eo.track.key_interval = 4;  // the schedule alone: keys at frames 0 and 4
    eo.track.key_topology = false;
    eo.track.max_error = 1e9;
    eo.track.max_error_share = 1.0;
    eo.texture.enabled = true;
    eo.texture.bitrate_kbps = 200;
    stream = dir / "s.tmv";
    (void)encode_sequence(seq, stream, eo);
    PackageOptions po;
    po.run = eo;
    po.ladder = {{1.0, 2.5e-4, 64, 200}, {0.5, 1e-3, 32, 60}};
    package = dir / "pkg";
    (void)package_sequence(seq, package, po);
  }
};

TEST(FrameSource, AStreamAndAPackageGiveTheirFramesWithTheirPictures) {
  const Inputs in;
  for (const fs::path& input : {in.stream, in.package}) {
    FrameSource source = FrameSource::open(input.string());
    const SourceInfo& info = source.info();
    EXPECT_EQ(info.package, input == in.package);
    EXPECT_EQ(info.frames, 8u);
    EXPECT_TRUE(info.texture);
    ASSERT_EQ(info.groups.size(), 2u);
    EXPECT_EQ(info.groups[1].first_frame, 4u);
    Collect all;
    const SourceRead read = source.read(0, 100, all);
    EXPECT_EQ(read.decoded, 8u);
    EXPECT_EQ(read.written, 8u);
    EXPECT_EQ(all.finished, 1);
    ASSERT_EQ(all.groups.size(), 2u);
    EXPECT_EQ(all.groups[1].units, "mm");
    EXPECT_GT(all.groups[0].tolerance, 0.0);
    ASSERT_EQ(all.pictures.size(), 8u);
    EXPECT_EQ(all.pictures.at(5).size(), 64u * 64u * 3u);
    // A range decodes the frames before its first in the group (pictures need them) but hands
    // over only its own, every second one; subdivided.
    SourceOptions o;
    o.every = 2;
    o.subdivide = 1;
    FrameSource some = FrameSource::open(input.string(), o);
    Collect part;
    const SourceRead r = some.read(5, 7, part);
    EXPECT_EQ(r.decoded, 3u);
    EXPECT_EQ(r.written, 2u);
    ASSERT_EQ(part.meshes.size(), 2u);
    EXPECT_EQ(part.meshes.begin()->first, 5u);
    EXPECT_EQ(part.meshes.at(5).faces.size(), 4 * all.meshes.at(5).faces.size());
    EXPECT_EQ(part.pictures.at(7), all.pictures.at(7));
    // One frame alone: the same as read with the others.
    const DecodedFrame one = source.frame_at(6);
    EXPECT_EQ(one.mesh.positions, all.meshes.at(6).positions);
    EXPECT_EQ(one.picture.rgb, all.pictures.at(6));
  }
  // The package's coarser rendition: fewer vertices, smaller pictures; no such rendition refused.
  FrameSource package = FrameSource::open(in.package.string());
  EXPECT_EQ(package.info().renditions, 2u);
  package.set_rendition(1);
  EXPECT_EQ(package.info().rendition, "r1");
  EXPECT_EQ(package.info().texture_width, 32);
  Collect coarse;
  (void)package.read(0, 3, coarse);
  EXPECT_EQ(coarse.pictures.at(0).size(), 32u * 32u * 3u);
  EXPECT_THROW(package.set_rendition(2), Error);
  SourceOptions two;
  two.rendition = 2;
  EXPECT_THROW((void)FrameSource::open(in.package.string(), two), Error);
}

TEST(FrameSource, ADamagedGroupIsNamedOrLeftOut) {
  const Inputs in;
  // The stream's second segment damaged (a byte of its payload flipped).
  const StreamReader reader = StreamReader::open(in.stream);
  std::vector<std::uint8_t> bytes = test::read_bytes(in.stream);
  bytes[reader.segments()[1].offset + 40] ^= 0x10;
  const fs::path damaged = in.dir / "damaged.tmv";
  std::ofstream(damaged, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  FrameSource strict = FrameSource::open(damaged.string());
  Collect a;
  EXPECT_THROW((void)strict.read(0, 7, a), DecodeError);
  SourceOptions o;
  o.skip_damaged = true;
  FrameSource lenient = FrameSource::open(damaged.string(), o);
  Collect b;
  std::vector<DamagedGroup> reported;
  const SourceRead r = lenient.read(0, 7, b, {}, [&](const DamagedGroup& d) { reported.push_back(d); });
  EXPECT_EQ(r.written, 4u);
  ASSERT_EQ(reported.size(), 1u);
  EXPECT_EQ(reported[0].first_frame, 4u);
  EXPECT_NE(reported[0].error.find("segment 1"), std::string::npos) << reported[0].error;
}

TEST(FrameSource, ADecodedStreamIsEvaluatedAsItsDecodedFiles) {
  const Inputs in;
  const Sequence ref = Sequence::open((in.dir / "s/frames").string());
  FrameSource source = FrameSource::open(in.stream.string());
  CompareOptions co;
  co.sampling.count = 5000;
  const SequenceEvaluation e = evaluate_source(ref, source, 0, nullptr, co);
  ASSERT_EQ(e.frames.size(), 8u);
  EXPECT_GT(e.colour_y_psnr.frames, 0u);  // the pictures are the test frames' textures
  EXPECT_LT(e.c2m_mean_abs.mean, 0.01 * e.ref_diagonal_frame0);
  // A range of the stream against as many reference frames.
  const Sequence four = ref.select(FrameRange{2, 5, 1});
  const SequenceEvaluation part = evaluate_source(four, source, 2, nullptr, co);
  ASSERT_EQ(part.frames.size(), 4u);
  EXPECT_DOUBLE_EQ(part.frames[0].c2m.mean_abs, e.frames[2].c2m.mean_abs);
  EXPECT_TRUE(is_package(in.package.string()));
  EXPECT_TRUE(is_package((in.package / "manifest.json").string()));
  EXPECT_FALSE(is_package(in.stream.string()));
}

}  // namespace
}  // namespace tempomesh
