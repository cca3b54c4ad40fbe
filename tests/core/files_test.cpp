#include "tempomesh/core/files.h"
#include "support/shapes.h"
#include "tempomesh/core/error.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

namespace tempomesh {
namespace {

using test::listing;
std::string slurp(const std::filesystem::path& p) { return test::read_text(p); }

TEST(Files, ReadsARegularFileWhole) {
  test::TempDir dir;
  const auto p = dir.write("a.txt", "hello");
  EXPECT_EQ(read_regular_file(p), "hello");
  EXPECT_EQ(read_regular_file(dir.write("empty", "")), "");
}

TEST(Files, RefusesWhatIsNotARegularFile) {
  test::TempDir dir;
  auto message = [](const std::filesystem::path& p) {
    try {
      (void)read_regular_file(p);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  EXPECT_NE(message(dir.path()).find("is a folder"), std::string::npos);
  EXPECT_NE(message("/dev/zero").find("is a device"), std::string::npos);
  EXPECT_NE(message(dir / "missing").find("no such file"), std::string::npos);
  // A FIFO must be refused, not waited on (opening it for reading blocks).
  const auto fifo = dir / "pipe.obj";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(message(fifo).find("is a FIFO"), std::string::npos);
  // A symbolic link to a device is the device.
  std::filesystem::create_symlink("/dev/zero", dir / "zero.obj");
  EXPECT_NE(message(dir / "zero.obj").find("is a device"), std::string::npos);
  EXPECT_THROW(check_regular_file(fifo), IoError);
  EXPECT_NO_THROW(check_regular_file(dir.write("b", "x")));
}

TEST(Files, RefusesAFileLargerThanTheLimit) {
  test::TempDir dir;
  const auto p = dir.write("big", std::string(1000, 'x'));
  EXPECT_EQ(read_regular_file(p, 1000).size(), 1000u);
  try {
    (void)read_regular_file(p, 999);
    FAIL() << "read past the limit";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("1000 bytes, more than the 999"), std::string::npos) << e.what();
  }
}

TEST(Files, StagedFileReplacesOnlyOnCommit) {
  test::TempDir dir;
  const auto p = dir.write("out.tmv", "old");
  {
    StagedFile staged(p);
    EXPECT_EQ(staged.temp().parent_path(), p.parent_path());  // same folder: the rename is atomic
    std::ofstream(staged.temp(), std::ios::binary) << "new";
    EXPECT_EQ(slurp(p), "old");  // untouched until committed
  }
  EXPECT_EQ(slurp(p), "old");  // destroyed uncommitted: the old file stays, no temporary is left
  EXPECT_EQ(listing(dir.path()), std::vector<std::string>{"out.tmv"});
  {
    StagedFile staged(p);
    std::ofstream(staged.temp(), std::ios::binary) << "new";
    staged.commit();
    EXPECT_THROW(staged.commit(), IoError);
  }
  EXPECT_EQ(slurp(p), "new");
  EXPECT_EQ(listing(dir.path()), std::vector<std::string>{"out.tmv"});
}

TEST(Files, StagedFileNamesTheDestinationWhenItCannotCreate) {
  try {
    StagedFile staged("/nonexistent-folder/out.tmv");
    FAIL() << "created";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/out.tmv: cannot create"), std::string::npos);
  }
  // A rename that fails says why (it once said "Success").
  test::TempDir dir;
  std::filesystem::create_directories(dir / "taken" / "inner");
  StagedFile staged(dir / "taken");
  try {
    staged.commit();
    FAIL() << "renamed a file over a folder";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot move into place: Is a directory"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(listing(dir.path()), std::vector<std::string>{"taken"});
}

TEST(Files, WriteFileAtomicallyWritesAllOrNothing) {
  test::TempDir dir;
  const auto p = dir / "a.obj";
  write_file_atomically(p, "v 0 0 0\n");
  EXPECT_EQ(slurp(p), "v 0 0 0\n");
  write_file_atomically(p, "v 1 1 1\n");
  EXPECT_EQ(slurp(p), "v 1 1 1\n");
  EXPECT_THROW(write_file_atomically(dir / "missing" / "a.obj", "x"), IoError);
}

TEST(Files, OutputSetTouchesNothingUntilCommitted) {
  test::TempDir dir;
  const auto old_frame = dir.write("frames/00000.obj", "old");
  {
    OutputSet set;
    set.make_folder(dir / "frames");
    set.make_folder(dir / "new" / "deep");
    set.write(dir / "frames" / "00000.obj", "new0");
    set.write(dir / "frames" / "00001.obj", "new1");
    set.write(dir / "new" / "deep" / "x", "x");
    EXPECT_THROW(set.write(dir / "frames" / "00001.obj", "again"), IoError);
    EXPECT_EQ(slurp(old_frame), "old");
    // Not committed (a failed run): the old frame stays, nothing new is left,
    // and the folders the set made are removed again.
  }
  EXPECT_EQ(slurp(old_frame), "old");
  EXPECT_EQ(listing(dir / "frames"), std::vector<std::string>{"00000.obj"});
  EXPECT_FALSE(std::filesystem::exists(dir / "new"));
  {
    OutputSet set;
    set.make_folder(dir / "new");
    set.write(dir / "frames" / "00000.obj", "new0");
    set.write(dir / "new" / "x", "x");
    EXPECT_EQ(set.commit().size(), 2u);
  }
  EXPECT_EQ(slurp(old_frame), "new0");
  EXPECT_EQ(slurp(dir / "new" / "x"), "x");
  EXPECT_EQ(listing(dir / "frames"), std::vector<std::string>{"00000.obj"});
}

TEST(Files, OutputSetKeepsAFolderThatOthersFilled) {
  test::TempDir dir;
  {
    OutputSet set;
    set.make_folder(dir / "out");
    std::ofstream(dir / "out" / "someone_elses.txt") << "keep";
  }
  EXPECT_EQ(slurp(dir / "out" / "someone_elses.txt"), "keep");
}

TEST(Files, SameFileSeesThroughLinks) {
  test::TempDir dir;
  const auto a = dir.write("a", "x");
  std::filesystem::create_symlink(a, dir / "link");
  std::filesystem::create_hard_link(a, dir / "hard");
  EXPECT_TRUE(same_file(a, dir / "link"));
  EXPECT_TRUE(same_file(a, dir / "hard"));
  EXPECT_TRUE(same_file(a, dir / "." / "a"));
  EXPECT_FALSE(same_file(a, dir.write("b", "x")));
  EXPECT_FALSE(same_file(a, dir / "missing"));
}

}  // namespace
}  // namespace tempomesh
