#include "tempomesh/io/sequence.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"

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
