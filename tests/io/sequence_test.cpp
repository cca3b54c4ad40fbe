#include "tempomesh/io/sequence.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"
#include "tempomesh/io/frame_files.h"
#include "tempomesh/io/summary.h"

#include <gtest/gtest.h>

namespace tempomesh {
namespace {

TEST(NaturalSort, NumbersCompareByValue) {
  EXPECT_TRUE(natural_less("2.obj", "10.obj"));
  EXPECT_FALSE(natural_less("10.obj", "2.obj"));
  EXPECT_TRUE(natural_less("mesh_9", "mesh_10"));
  EXPECT_TRUE(natural_less("a", "b"));
  EXPECT_TRUE(natural_less("frame5", "frame005"));  // equal value: shorter first, deterministic
  EXPECT_FALSE(natural_less("x1", "x1"));
  EXPECT_TRUE(natural_less("99999999999999999999998", "99999999999999999999999"));  // no overflow
}

class SequenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i : {1, 2, 10, 3}) {
      Mesh m = test::cube(static_cast<double>(i));
      write_mesh(dir_ / (std::to_string(i) + ".obj"), m);
    }
    dir_.write("notes.txt", "not a mesh");
    dir_.write("1.mtl", "newmtl x\n");
  }
  static std::string fmt_name(int i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "f_%05d.ply", i);
    return buf;
  }
  test::TempDir dir_;
};

TEST_F(SequenceTest, FolderSortsNumerically) {
  const Sequence s = Sequence::open(dir_.path().string());
  EXPECT_EQ(s.kind(), "folder");
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(std::filesystem::path(s.frame_name(0)).filename(), "1.obj");
  EXPECT_EQ(std::filesystem::path(s.frame_name(2)).filename(), "3.obj");
  EXPECT_EQ(std::filesystem::path(s.frame_name(3)).filename(), "10.obj");
  EXPECT_DOUBLE_EQ(s.load(3).positions[7].x(), 10.0);
}

TEST(FrameRangeParse, RangesAndErrors) {
  FrameRange r = FrameRange::parse("3-7");
  EXPECT_EQ(r.first, 3u);
  EXPECT_EQ(r.last, 7u);
  EXPECT_EQ(r.every, 1u);
  r = FrameRange::parse("12");
  EXPECT_EQ(r.first, 12u);
  EXPECT_EQ(r.last, 12u);
  r = FrameRange::parse("5-");
  EXPECT_EQ(r.first, 5u);
  EXPECT_EQ(r.last, std::numeric_limits<std::size_t>::max());
  EXPECT_FALSE(r.all());
  EXPECT_TRUE(FrameRange::parse("0-").all());
  for (const char* bad : {"", "-", "-4", "a-b", "3-2", "1-2-3", "1.5", "99999999999999999999999"}) {
    try {
      (void)FrameRange::parse(bad, "--ref-frames");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--ref-frames"), std::string::npos) << e.what();
    }
  }
}

TEST_F(SequenceTest, FrameReaderReadsInOrderAheadOrNot) {
  const Sequence s = Sequence::open(dir_.path().string());  // 1 2 3 10
  for (std::size_t ahead : {0u, 1u, 3u, 10u}) {
    FrameReader reader(s, ahead);
    for (double size : {1.0, 2.0, 3.0, 10.0}) {
      double seconds = -1.0;
      const std::shared_ptr<const Mesh> m = reader.next(&seconds);
      ASSERT_TRUE(m) << ahead;
      EXPECT_DOUBLE_EQ(m->positions[7].x(), size) << ahead;
      EXPECT_GE(seconds, 0.0);
    }
    EXPECT_EQ(reader.frames_read(), 4u);
    EXPECT_FALSE(reader.next());
  }
  EXPECT_EQ(FrameReader(s).frames_read(), 0u);
  // A damaged frame ahead: its error comes when it is asked for, after the frames before it.
  dir_.write("3.obj", "v 0 0 0\nf 1 2 3\n");
  FrameReader reader(s, 3);
  EXPECT_TRUE(reader.next());
  EXPECT_TRUE(reader.next());
  EXPECT_THROW((void)reader.next(), IoError);
  const std::shared_ptr<const Mesh> after = reader.next();  // the frame after the damaged one
  ASSERT_TRUE(after);
  EXPECT_DOUBLE_EQ(after->positions[7].x(), 10.0);
  EXPECT_FALSE(reader.next());
  // Left with frames still being read: the destructor waits for them.
  FrameReader early(s, 3);
  EXPECT_TRUE(early.next());
}

TEST_F(SequenceTest, SelectChoosesFramesAndComposes) {
  const Sequence all = Sequence::open(dir_.path().string());  // 1 2 3 10
  FrameRange r;
  r.first = 1;
  r.every = 2;
  const Sequence odd = all.select(r);  // frames 1 and 3: 2.obj, 10.obj
  ASSERT_EQ(odd.size(), 2u);
  EXPECT_TRUE(odd.selected());
  EXPECT_EQ(odd.source_size(), 4u);
  EXPECT_EQ(odd.source_frame(0), 1u);
  EXPECT_EQ(odd.source_frame(1), 3u);
  EXPECT_EQ(std::filesystem::path(odd.frame_name(1)).filename(), "10.obj");
  EXPECT_DOUBLE_EQ(odd.load(1).positions[7].x(), 10.0);
  EXPECT_THROW((void)odd.load(2), IoError);
  // A selection of a selection counts in the selection and maps to the source.
  const Sequence last = odd.select(FrameRange::parse("1"));
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last.source_frame(0), 3u);
  EXPECT_DOUBLE_EQ(last.load(0).positions[7].x(), 10.0);
  // A range past the end is clipped; one that starts past it holds nothing.
  EXPECT_EQ(all.select(FrameRange::parse("2-100")).size(), 2u);
  EXPECT_THROW((void)all.select(FrameRange::parse("4-")), IoError);
  // Outputs in the source's folder stay refused by the selection.
  EXPECT_TRUE(odd.reads(dir_ / "1.obj"));
  // Every-th from near the largest count does not wrap around.
  FrameRange huge;
  huge.first = 3;
  huge.every = std::numeric_limits<std::size_t>::max();
  EXPECT_EQ(all.select(huge).size(), 1u);
}

TEST_F(SequenceTest, PrintfPattern) {
  for (int i : {0, 7, 12}) write_mesh(dir_ / fmt_name(i), test::cube(1.0 + i));
  const Sequence s = Sequence::open((dir_.path() / "f_%05d.ply").string());
  EXPECT_EQ(s.kind(), "pattern");
  ASSERT_EQ(s.size(), 3u);
  EXPECT_DOUBLE_EQ(s.load(2).positions[7].x(), 13.0);
  const Sequence plain = Sequence::open((dir_.path() / "%d.obj").string());
  EXPECT_EQ(plain.size(), 4u);
}

TEST_F(SequenceTest, FilesAndSingleFile) {
  const Sequence s = Sequence::from_files({dir_ / "10.obj", dir_ / "1.obj"});
  EXPECT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s.load(0).positions[7].x(), 10.0);
  const Sequence one = Sequence::open((dir_ / "2.obj").string());
  EXPECT_EQ(one.kind(), "file");
  EXPECT_EQ(one.size(), 1u);
}

TEST_F(SequenceTest, SourceNamesWhatWasOpened) {
  EXPECT_EQ(Sequence::open(dir_.path().string()).source(), dir_.path().string());
  EXPECT_EQ(Sequence::from_files({dir_ / "10.obj", dir_ / "1.obj"}).source(), "2 files");
  EXPECT_EQ(Sequence::from_files({dir_ / "10.obj"}).source(), (dir_ / "10.obj").string());
}

TEST_F(SequenceTest, SummaryRangesOverTheFrames) {
  // Cubes of sides 1, 2, 3, 10 (the folder's order), plus a frame with other counts.
  write_mesh(dir_ / "20.obj", test::icosphere(1, 3.0));
  const Sequence s = Sequence::open(dir_.path().string());
  std::vector<std::size_t> seen;
  const SequenceSummary q = summarize_sequence(s, [&](std::size_t i, const MeshSummary& m) {
    seen.push_back(i);
    EXPECT_EQ(m.topology.components, 1u);
    EXPECT_TRUE(m.topology.closed());
  });
  EXPECT_EQ(seen, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(q.frames, 5u);
  EXPECT_EQ(q.min_vertices, 8u);
  EXPECT_EQ(q.max_vertices, 42u);  // icosphere(1)
  EXPECT_EQ(q.min_faces, 12u);
  EXPECT_EQ(q.max_faces, 80u);
  EXPECT_EQ(q.distinct_face_counts, 2u);
  EXPECT_EQ(q.face_count_changes, 1u);
  EXPECT_DOUBLE_EQ(q.bbox.max.x(), 10.0);
  EXPECT_NEAR(q.bbox.min.x(), -3.0, 1e-12);
  EXPECT_FALSE(q.all_uv);
  EXPECT_TRUE(q.all_closed && q.all_manifold && q.all_single_component);
  const MeshSummary m = summarize_mesh(test::cube(2.0));
  EXPECT_EQ(m.topology.vertices, 8u);
  EXPECT_DOUBLE_EQ(m.area, 24.0);
  EXPECT_DOUBLE_EQ(m.bbox.diagonal(), std::sqrt(12.0));
  EXPECT_EQ(m.edges.count, 18u);
}

TEST(FrameFiles, NamesAndFormats) {
  EXPECT_EQ(parse_frame_format("obj"), FrameFormat::obj);
  EXPECT_EQ(parse_frame_format("ply"), FrameFormat::ply);
  EXPECT_THROW(parse_frame_format("stl"), Error);
  EXPECT_EQ(frame_file_name(12, FrameFormat::obj), "00012.obj");
  EXPECT_EQ(frame_file_name(123456, FrameFormat::ply), "123456.ply");
  EXPECT_EQ(numbered_path("maps/e_%04d.ply", 7, 10), std::filesystem::path("maps/e_0007.ply"));
  EXPECT_EQ(numbered_path("maps/e.ply", 7, 10), std::filesystem::path("maps/e_00007.ply"));
  EXPECT_EQ(numbered_path("maps/e.ply", 0, 1), std::filesystem::path("maps/e.ply"));
  EXPECT_THROW(numbered_path("maps/e_%s.ply", 7, 10), Error);
}

TEST_F(SequenceTest, Errors) {
  EXPECT_THROW(Sequence::open((dir_ / "missing").string()), IoError);
  EXPECT_THROW(Sequence::open((dir_ / "q_%05d.obj").string()), IoError);  // nothing matches
  EXPECT_THROW(Sequence::open((dir_ / "q_%s.obj").string()), IoError);    // not an integer conversion
  EXPECT_THROW(Sequence::open((dir_ / "%d_%d.obj").string()), IoError);   // two conversions
  EXPECT_THROW(Sequence::open((dir_ / "notes.txt").string()), IoError);
  test::TempDir empty;
  EXPECT_THROW(Sequence::open(empty.path().string()), IoError);
  const Sequence s = Sequence::open(dir_.path().string());
  EXPECT_THROW((void)s.load(4), IoError);
  // A bad frame names its own file.
  dir_.write("11.obj", "v 0 0 0\nf 1 2 3\n");
  const Sequence bad = Sequence::open(dir_.path().string());
  try {
    (void)bad.load(4);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("11.obj"), std::string::npos);
  }
}

}  // namespace
}  // namespace tempomesh

namespace tempomesh {
namespace {

TEST(SequenceTextures, OneImagePerFrameInFrameOrder) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "m");
  for (int i : {1, 2, 10}) write_mesh(dir / ("m/" + std::to_string(i) + ".obj"), test::cube(1.0, true));
  for (int i : {10, 2, 1}) dir.write("tex/t" + std::to_string(i) + ".png", "x");
  dir.write("tex/notes.txt", "not an image");
  SequenceOptions o;
  o.textures = (dir / "tex").string();
  const Sequence folder = Sequence::open((dir / "m").string(), o);
  ASSERT_EQ(folder.textures().size(), 3u);
  EXPECT_EQ(folder.load(0).texture_path, (dir / "tex/t1.png").string());
  EXPECT_EQ(folder.load(2).texture_path, (dir / "tex/t10.png").string());
  EXPECT_TRUE(folder.reads(dir / "tex/t2.png"));  // an output may not overwrite a texture
  o.textures = (dir / "tex/t%d.png").string();
  const Sequence pattern = Sequence::open((dir / "m").string(), o);
  EXPECT_EQ(pattern.load(1).texture_path, (dir / "tex/t2.png").string());
  // Not one per frame, none at all, no such folder: one-line errors naming the textures.
  dir.write("tex/t11.png", "x");
  o.textures = (dir / "tex").string();
  try {
    (void)Sequence::open((dir / "m").string(), o);
    FAIL() << "4 images for 3 frames accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("4 images for 3 frames"), std::string::npos) << e.what();
  }
  o.textures = (dir / "m").string();
  EXPECT_THROW((void)Sequence::open((dir / "m").string(), o), IoError);
  o.textures = (dir / "nowhere").string();
  EXPECT_THROW((void)Sequence::open((dir / "m").string(), o), IoError);
}

TEST(SequenceTextures, UvFromTopTurnsVOver) {
  test::TempDir dir;
  const auto path =
      dir.write("t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0.1\nvt 0.5 0.0\nvt 0.75 1.0\nf 1/1 2/2 3/3\n");
  ReadOptions ro;
  EXPECT_DOUBLE_EQ(read_mesh(path, ro).uvs[0].y(), 0.1);
  ro.uv_from_top = true;
  const Mesh m = read_mesh(path, ro);
  EXPECT_DOUBLE_EQ(m.uvs[0].x(), 0.25);
  EXPECT_DOUBLE_EQ(m.uvs[0].y(), 0.9);
  EXPECT_DOUBLE_EQ(m.uvs[2].y(), 0.0);
}

}  // namespace
}  // namespace tempomesh
