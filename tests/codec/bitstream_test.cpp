// The pinned bitstream: the encoder reproduces every golden stream of the
// current format version byte for byte, and the decoder reproduces the integer
// positions, faces and UVs recorded when each version's goldens were written.
// Older versions' folders keep decoding to their records too. A change that
// moves one byte fails here; a deliberate format change adds a version folder
// (tests/codec/make_test_streams.cpp) and leaves the old ones alone.
#include "codec/test_streams.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <set>

namespace tempomesh {
namespace {

using test::read_bytes;

using test::test_path;

/// The lines of `dir/decoded.txt` for `name`.
std::vector<std::string> recorded_hashes(const std::filesystem::path& dir, const std::string& name) {
  std::ifstream in(dir / "decoded.txt");
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);)
    if (line.rfind(name + " ", 0) == 0) out.push_back(line);
  return out;
}

TEST(Bitstream, TheEncoderReproducesEveryGoldenStreamByteForByte) {
  ASSERT_FALSE(test::golden_streams().empty());
  std::size_t held = 0;
  for (const test::GoldenStream& g : test::golden_streams()) {
    if (*g.input_since != '\0') {
      // The sample's own encoder output is pinned in pipeline_test (EncodeSequenceOutputIsPinned).
      std::printf("%s: its input changed with %s; its decoding is still pinned\n", g.name, g.input_since);
      continue;
    }
    ++held;
    const std::vector<std::uint8_t> golden = read_bytes(test::golden_dir() / g.name);
    ASSERT_GT(golden.size(), 1000u) << g.name;
    const auto path = test_path(g.name);
    g.write(path);
    const std::vector<std::uint8_t> now = read_bytes(path);
    std::filesystem::remove(path);
    ASSERT_EQ(now.size(), golden.size()) << g.name << ": the encoder's output changed size";
    std::size_t first_difference = now.size();
    for (std::size_t i = 0; i < now.size() && first_difference == now.size(); ++i)
      if (now[i] != golden[i]) first_difference = i;
    EXPECT_EQ(first_difference, now.size())
        << g.name << ": the encoder's output differs from byte " << first_difference;
  }
  EXPECT_GE(held, 1u);
}

TEST(Bitstream, EveryVersionsGoldenStreamsDecodeToTheirRecordedValues) {
  std::size_t versions = 0, streams = 0;
  for (const auto& entry : std::filesystem::directory_iterator(TEMPOMESH_TEST_STREAMS)) {
    if (!entry.is_directory() || entry.path().filename().string().rfind('v', 0) != 0) continue;
    ++versions;
    for (const auto& file : std::filesystem::directory_iterator(entry.path())) {
      const std::string name = file.path().filename().string();
      if (name.rfind("golden_", 0) != 0) continue;
      ++streams;
      const std::vector<std::string> recorded = recorded_hashes(entry.path(), name);
      const std::vector<std::string> now = test::decoded_hashes(file.path());
      ASSERT_FALSE(recorded.empty()) << file.path() << " has no record in decoded.txt";
      ASSERT_EQ(now.size(), recorded.size()) << file.path();
      for (std::size_t i = 0; i < now.size(); ++i) EXPECT_EQ(now[i], recorded[i]) << file.path();
    }
  }
  EXPECT_GE(versions, 1u);
  EXPECT_GE(streams, 2u);
}

TEST(Bitstream, EveryVersionsMustFailStreamsKeepFailingWithTheirMessages) {
  std::size_t checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(TEMPOMESH_TEST_STREAMS)) {
    if (!entry.is_directory() || entry.path().filename().string().rfind('v', 0) != 0) continue;
    std::ifstream in(entry.path() / "failures.txt");
    ASSERT_TRUE(in) << entry.path() << " has no failures.txt";
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      const std::string name = line.substr(0, line.find('\t'));
      EXPECT_EQ(test::failure_record(entry.path() / name), line) << entry.path() / name;
      ++checked;
    }
  }
  EXPECT_GE(checked, 10u);
}

TEST(Bitstream, TheGoldensCoverKeysInterFramesUvsAndSeveralSegments) {
  // The pins mean something only if the goldens exercise every part of the format.
  for (const test::GoldenStream& g : test::golden_streams()) {
    const StreamReader r = StreamReader::open(test::golden_dir() / g.name);
    EXPECT_TRUE(r.info().has_uvs) << g.name;
    EXPECT_TRUE(r.info().indexed) << g.name;
    EXPECT_GE(r.segments().size(), 2u) << g.name;
    for (const SegmentInfo& s : r.segments()) EXPECT_GE(s.frames, 2u) << g.name;
    std::set<std::string> positions;
    for (const std::string& line : recorded_hashes(test::golden_dir(), g.name))
      positions.insert(line.substr(line.find("positions="), 26));
    EXPECT_EQ(positions.size(), r.info().frames) << g.name << ": every frame moves";
  }
}

}  // namespace
}  // namespace tempomesh
