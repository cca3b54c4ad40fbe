// The one frame driver (pipeline/driver.h) and its options (pipeline/options.h): a sink written
// here in a few lines gets every group, in order, as the stream writer does; errors name the
// frames; the defaults come from the source once; every option has one range check.
#include "tempomesh/pipeline/driver.h"
#include "tempomesh/pipeline/encode.h"
#include "tempomesh/pipeline/options.h"

#include "support/shapes.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/error.h"
#include "tempomesh/io/io.h"
#include "tempomesh/sample/sample.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace tempomesh {
namespace {

// --- A test-only sink: the frames and the bytes (tracked meshes, uncompressed) of each group.
class CountingSink : public GroupSink {
 public:
  struct Group {
    std::size_t first = 0, frames = 0, remeshed = 0;
    std::uint64_t bytes = 0;
  };
  void begin(const RunSetup& setup) override {
    setup_ = setup;
    begun_ += 1;
  }
  void write(const TrackedGroup& g) override {
    Group out{g.frames.front().frame, g.frames.size(), g.frames[g.remeshed].frame, 0};
    for (const TrackedFrame& t : g.frames) {
      EXPECT_EQ(t.key, &t == &g.frames.front());
      EXPECT_EQ(t.mesh.faces, g.frames.front().mesh.faces);  // one connectivity per group
      out.bytes += uncompressed_bytes(t.mesh);
    }
    groups_.push_back(out);
  }
  void finish() override { finished_ += 1; }
  [[nodiscard]] const std::vector<Group>& groups() const { return groups_; }
  [[nodiscard]] const RunSetup& setup() const { return setup_; }
  int begun_ = 0, finished_ = 0;

 private:
  RunSetup setup_;
  std::vector<Group> groups_;
};
// --- (end of the sink)

/// The sample's frames as OBJ files in `dir`.
Sequence sample(const test::TempDir& dir, std::size_t frames) {
  SampleOptions so;
  so.frames = frames;
  so.target_faces = 3000;
  write_sample(dir / "s", so);
  return Sequence::open((dir / "s/frames").string());
}

TEST(Driver, ASinkGetsEveryGroupInOrderAsTheStreamWriterDoes) {
  test::TempDir dir;
  const Sequence seq = sample(dir, 9);
  for (const KeyPlacement placement : {KeyPlacement::centre, KeyPlacement::first}) {
    PipelineOptions o;
    o.track.key_interval = 4;
    o.track.key_placement = placement;
    CountingSink counting;
    StreamSink stream(dir / "s.tmv", o);
    std::size_t progress = 0;
    const RunReport run = run_pipeline(seq, o, {&counting, &stream}, {[&](std::size_t n) { progress = n; }});
    EXPECT_EQ(progress, 9u);
    EXPECT_EQ(counting.begun_, 1);
    EXPECT_EQ(counting.finished_, 1);
    EXPECT_EQ(counting.setup().frames, 9u);
    EXPECT_EQ(counting.setup().units, "mm");
    // The groups tile the frames, at most the interval long, each remeshed at its own frame.
    const auto& groups = counting.groups();
    ASSERT_EQ(groups.size(), run.groups);
    std::size_t next = 0;
    for (const auto& g : groups) {
      EXPECT_EQ(g.first, next);
      EXPECT_LE(g.frames, 4u);
      EXPECT_GE(g.remeshed, g.first);
      EXPECT_LT(g.remeshed, g.first + g.frames);
      if (placement == KeyPlacement::first) {
        EXPECT_EQ(g.remeshed, g.first);
      }
      EXPECT_GT(g.bytes, 0u);
      next += g.frames;
    }
    EXPECT_EQ(next, 9u);
    // The stream's segments are the sink's groups.
    const StreamReader reader = StreamReader::open(dir / "s.tmv");
    ASSERT_EQ(reader.segments().size(), groups.size());
    for (std::size_t k = 0; k < groups.size(); ++k) {
      EXPECT_EQ(reader.segments()[k].first_frame, groups[k].first);
      EXPECT_EQ(reader.segments()[k].frames, groups[k].frames);
    }
    EXPECT_EQ(stream.report().key_frames, groups.size());
  }
}

TEST(Driver, AChunkTakesItsDefaultsFromTheInputsFirstFrame) {
  test::TempDir dir;
  const Sequence seq = sample(dir, 6);
  CountingSink whole, chunk;
  (void)run_pipeline(seq, {}, {&whole});
  (void)run_pipeline(seq.select(FrameRange{3, 5, 1}), {}, {&chunk});
  EXPECT_EQ(chunk.setup().diagonal, whole.setup().diagonal);  // frame 0's, not frame 3's
  EXPECT_EQ(chunk.setup().frames, 3u);
  ASSERT_TRUE(chunk.setup().chunk.has_value());
  EXPECT_EQ(*chunk.setup().chunk, (ChunkInfo{3, 1, 6}));
  EXPECT_FALSE(whole.setup().chunk.has_value());
  EXPECT_EQ(chunk.groups().front().first, 0u);  // frames of the run, numbered from its first
}

TEST(Driver, ErrorsNameTheFrameOrTheGroup) {
  test::TempDir dir;
  const Sequence seq = sample(dir, 4);
  struct Failing : CountingSink {
    void write(const TrackedGroup&) override { throw MeshError("the sink refused"); }
  } failing;
  try {
    (void)run_pipeline(seq, {}, {&failing});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frames 0-"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("the sink refused"), std::string::npos) << e.what();
  }
  // A texture track on frames without textures: the first frame, named, before any group.
  std::vector<std::filesystem::path> bare;
  for (std::size_t i = 0; i < 3; ++i) {
    Mesh m = seq.load(i);
    m.texture_path.clear();
    bare.push_back(dir / ("bare" + std::to_string(i) + ".ply"));
    write_mesh(bare.back(), m);
  }
  PipelineOptions textured;
  textured.texture.enabled = true;
  CountingSink none;
  try {
    (void)run_pipeline(Sequence::from_files(bare), textured, {&none});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 0 ("), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no texture"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(none.groups().empty());
}

TEST(Options, OneRangeCheckPerOptionAndTheLadderOverridesThem) {
  PipelineOptions o;
  EXPECT_NO_THROW(check_options(o));
  const auto refused = [](PipelineOptions bad, const char* option) {
    try {
      check_options(bad);
    } catch (const UsageError& e) {
      return std::string(e.what()).find(option) != std::string::npos;
    }
    return false;
  };
  PipelineOptions bad = o;
  bad.uv_bits = 21;
  EXPECT_TRUE(refused(bad, "--uv-bits"));
  bad = o;
  bad.texture.bitrate_kbps = 0;
  EXPECT_TRUE(refused(bad, "--texture-bitrate"));
  bad = o;
  bad.texture.size = 8;
  EXPECT_TRUE(refused(bad, "--texture-size"));
  bad = o;
  bad.tolerance_share = 0.5;
  EXPECT_TRUE(refused(bad, "--tolerance-share"));
  // A ladder step is the run's options with its overrides, checked by the same ranges.
  const std::vector<Rendition> ladder = parse_ladder("1:2.5e-4:1024:6000,0.4:7.5e-4:512:1");
  ASSERT_EQ(ladder.size(), 2u);
  const PipelineOptions r = rendition_options(o, ladder[1]);
  EXPECT_EQ(r.tolerance_share, 7.5e-4);
  EXPECT_EQ(r.texture.size, 512);
  EXPECT_EQ(r.texture.bitrate_kbps, 1);
  EXPECT_DOUBLE_EQ(tolerance_of(r, 1000.0), 0.75);
  EXPECT_THROW((void)parse_ladder("1:2.5e-4:1024:0"), UsageError);
  EXPECT_THROW((void)parse_ladder("1:0.2:1024:600"), UsageError);
  EXPECT_EQ(ladder_step_text(ladder[1]), "0.4:0.00075:512:1");
  // The atlas: at most the input's texture, even sides; 0 takes it (at most 2048).
  EXPECT_EQ(atlas_size(512, 1024, 512), std::make_pair(512, 256));
  EXPECT_EQ(atlas_size(4096, 1024, 512), std::make_pair(1024, 512));
  EXPECT_EQ(atlas_size(0, 4096, 4096), std::make_pair(2048, 2048));
}

}  // namespace
}  // namespace tempomesh
