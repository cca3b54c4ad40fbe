// Joining chunks (codec/concat.h): the joined stream is the chunks' segments
// byte for byte, renumbered; chunks that do not tile their input are refused.
#include "tempomesh/codec/concat.h"
#include "tempomesh/codec/stream.h"

#include "codec/test_streams.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace tempomesh {
namespace {

namespace fs = std::filesystem;

using test::test_path;

struct ChunkSpec {
  int first = 0, frames = 0;  ///< Input frames [first, first + frames).
  std::uint32_t step = 1, input_frames = 16;
  double tolerance = test::kStreamTolerance;
  double fps = 30.0;
  std::string units = "m";
  bool texture = true;
  bool record = true;
};

/// Fake video packets: input frame f's packet is its number repeated f % 5 + 1 times.
std::vector<std::uint8_t> packet(int frame) {
  return std::vector<std::uint8_t>(static_cast<std::size_t>(frame % 5 + 1), static_cast<std::uint8_t>(frame));
}

/// Writes input frames [first, first + frames) of the sphere sequence as a chunk: a key
/// every kStreamKeyEvery frames of the chunk, from its first.
fs::path write_chunk(const std::string& name, const ChunkSpec& c) {
  const fs::path path = test_path(name);
  StreamWriterOptions o;
  o.tolerance = c.tolerance;
  o.fps = c.fps;
  o.units = c.units;
  if (c.texture) {
    o.texture_codec = kTextureCodecAv1;
    o.texture_width = 64;
    o.texture_height = 32;
  }
  if (c.record) o.chunk = ChunkInfo{static_cast<std::uint32_t>(c.first), c.step, c.input_frames};
  StreamWriter w(path, o);
  std::vector<std::vector<std::uint8_t>> packets;
  for (int k = 0; k < c.frames; ++k) {
    const int t = c.first + k * static_cast<int>(c.step);
    const Mesh f = test::beside(test::stream_frame(t), path);
    if (k % test::kStreamKeyEvery == 0) {
      if (k > 0 && c.texture) w.set_texture(std::move(packets));
      packets.clear();
      w.add_key(f);
    } else {
      w.add_frame(f.positions);
    }
    packets.push_back(packet(t));
  }
  if (c.texture) w.set_texture(std::move(packets));
  w.finish();
  return path;
}

/// Every decoded frame's grid positions, by frame number.
std::map<std::size_t, std::vector<codec::IVec3>> grids(const StreamReader& r, std::size_t offset = 0) {
  std::map<std::size_t, std::vector<codec::IVec3>> out;
  for (std::size_t i = 0; i < r.segments().size(); ++i)
    r.decode_segment_grid(i, [&](std::size_t f, const codec::QuantizedKey&,
                                 const std::vector<codec::IVec3>& q) { out[f + offset] = q; });
  return out;
}

std::string concat_error(const std::vector<fs::path>& inputs, const fs::path& output) {
  try {
    concat_streams(inputs, output);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Concat, JoinsChunksSegmentForSegmentAndDecodesLikeThem) {
  const std::vector<ChunkSpec> specs = {{0, 5}, {5, 7}, {12, 4}};
  std::vector<fs::path> chunks;
  for (std::size_t i = 0; i < specs.size(); ++i)
    chunks.push_back(write_chunk("chunk" + std::to_string(i) + ".tmv", specs[i]));
  const fs::path joined = test_path("joined.tmv");
  const ConcatResult result = concat_streams(chunks, joined);
  EXPECT_EQ(result.info.frames, 16u);
  ASSERT_EQ(result.parts.size(), 3u);
  EXPECT_EQ(result.parts[1].first_frame, 5u);
  EXPECT_EQ(result.parts[2].first_frame, 12u);
  EXPECT_EQ(result.bytes, fs::file_size(joined));

  const StreamReader out = StreamReader::open(joined);
  const StreamInfo& info = out.info();
  EXPECT_TRUE(info.indexed);
  EXPECT_EQ(info.version_minor, 2);
  EXPECT_EQ(info.frames, 16u);
  // Segments: 1 + 2 + 1 (a key every 5 frames of each chunk).
  ASSERT_EQ(info.segments, 4u);
  ASSERT_TRUE(info.chunk.has_value());
  EXPECT_EQ(*info.chunk, (ChunkInfo{0, 1, 16}));
  EXPECT_EQ(info.texture.codec, kTextureCodecAv1);
  EXPECT_EQ(info.fps, 30.0);
  EXPECT_EQ(info.tolerance, test::kStreamTolerance);

  // Each joined segment: the chunk's payload byte for byte; only the header's
  // number and first frame differ.
  std::size_t segment = 0;
  std::map<std::size_t, std::vector<codec::IVec3>> expected;
  Vec3 lo = Vec3::Constant(1e300), hi = -lo;
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    const StreamReader r = StreamReader::open(chunks[c]);
    lo = lo.cwiseMin(r.info().bbox_min);
    hi = hi.cwiseMax(r.info().bbox_max);
    for (const auto& [f, q] : grids(r, result.parts[c].first_frame)) expected[f] = q;
    for (std::size_t i = 0; i < r.segments().size(); ++i, ++segment) {
      const std::vector<std::uint8_t> a = r.segment_bytes(i), b = out.segment_bytes(segment);
      ASSERT_EQ(a.size(), b.size());
      EXPECT_TRUE(std::equal(a.begin() + 28, a.end(), b.begin() + 28)) << "segment " << segment;
      std::uint32_t number = 0, first = 0;
      std::memcpy(&number, b.data() + 4, 4);
      std::memcpy(&first, b.data() + 8, 4);
      EXPECT_EQ(number, segment);
      EXPECT_EQ(first, out.segments()[segment].first_frame);
      EXPECT_EQ(first, r.segments()[i].first_frame + result.parts[c].first_frame);
      EXPECT_EQ(out.segment_texture(segment).packets, r.segment_texture(i).packets);
    }
  }
  EXPECT_EQ(info.bbox_min, lo);
  EXPECT_EQ(info.bbox_max, hi);
  EXPECT_EQ(grids(out), expected);
  EXPECT_EQ(out.segment_texture(3).packets.front(), packet(12));

  // The joined stream joins again: a chunk of a longer input.
  const fs::path more = write_chunk("more.tmv", {16, 3, 1, 19});
  const fs::path part = write_chunk("part.tmv", {0, 16, 1, 19});
  const fs::path again = test_path("again.tmv");
  EXPECT_NE(concat_error({joined, more}, again).find("a chunk of a 19-frame input after"), std::string::npos);
  EXPECT_EQ(concat_streams({part, more}, again).info.frames, 19u);
  for (const fs::path& p : chunks) fs::remove(p);
  for (const fs::path& p : {joined, more, part, again}) fs::remove(p);
}

TEST(Concat, EveryNthFrameChunksJoinAtTheirStep) {
  ChunkSpec a{1, 3, 2, 20}, b{7, 4, 2, 20};
  a.texture = b.texture = false;
  const fs::path pa = write_chunk("step_a.tmv", a), pb = write_chunk("step_b.tmv", b);
  const fs::path out = test_path("step.tmv");
  const ConcatResult r = concat_streams({pa, pb}, out);
  EXPECT_EQ(r.info.frames, 7u);
  EXPECT_EQ(*r.info.chunk, (ChunkInfo{1, 2, 20}));
  EXPECT_EQ(StreamReader::open(out).info().version_minor, 2);
  b.first = 8;
  const fs::path gap = write_chunk("step_gap.tmv", b);
  EXPECT_NE(concat_error({pa, gap}, out).find("leaves a gap after"), std::string::npos);
  for (const fs::path& p : {pa, pb, gap, out}) fs::remove(p);
}

TEST(Concat, RefusesChunksThatDoNotTileOrAgree) {
  const fs::path a = write_chunk("a.tmv", {0, 5});
  const fs::path b = write_chunk("b.tmv", {5, 5});
  const fs::path out = test_path("refused.tmv");
  {
    std::ofstream keep(out);
    keep << "the user's file";
  }
  struct Case {
    ChunkSpec spec;
    const char* message;
  };
  ChunkSpec gap{6, 4}, overlap{4, 4}, tolerance{5, 5}, fps{5, 5}, units{5, 5}, texture{5, 5}, none{5, 5},
      length{5, 5};
  tolerance.tolerance = 2 * test::kStreamTolerance;
  fps.fps = 25.0;
  units.units = "mm";
  texture.texture = false;
  none.record = false;
  length.input_frames = 17;
  const std::vector<Case> cases = {
      {gap, "(input frames 6-9) leaves a gap after"},
      {overlap, "(input frames 4-7) overlaps or comes before"},
      {tolerance, "tolerance 0.004, but"},
      {fps, "fps 25, but"},
      {units, "units 'mm', but"},
      {texture, "texture track none, but"},
      {none, "no chunk record"},
      {length, "a chunk of a 17-frame input"},
  };
  for (const Case& c : cases) {
    const fs::path bad = write_chunk("bad.tmv", c.spec);
    const std::string message = concat_error({a, bad}, out);
    EXPECT_NE(message.find(c.message), std::string::npos) << message;
    EXPECT_EQ(test::read_text(out), "the user's file");
  }
  EXPECT_NE(concat_error({b, a}, out).find("overlaps or comes before"), std::string::npos);
  EXPECT_NE(concat_error({a, b}, a).find("the output is one of the inputs"), std::string::npos);
  EXPECT_EQ(StreamReader::open(a).info().frames, 5u);

  // A damaged segment (a flipped payload byte) is refused, not copied.
  std::vector<std::uint8_t> bytes = test::read_bytes(b);
  bytes[112 + 28 + 20] ^= 0x40;
  const fs::path damaged = test_path("damaged.tmv");
  std::ofstream(damaged, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  // Geometry-only chunks whose keys name "sphere.png" beside them join only beside them.
  ChunkSpec ga{0, 5}, gb{5, 5};
  ga.texture = gb.texture = false;
  const fs::path pa = write_chunk("geometry_a.tmv", ga), pb = write_chunk("geometry_b.tmv", gb);
  fs::create_directories(test_path("elsewhere"));
  const std::string moved = concat_error({pa, pb}, test_path("elsewhere") / "joined.tmv");
  EXPECT_NE(moved.find("name their texture (sphere.png) relative to its folder"), std::string::npos) << moved;
  EXPECT_FALSE(fs::exists(test_path("elsewhere") / "joined.tmv"));
  const fs::path beside = test_path("geometry_joined.tmv");
  EXPECT_EQ(concat_streams({pa, pb}, beside).info.frames, 10u);
  for (const fs::path& p : {pa, pb, beside, test_path("elsewhere")}) fs::remove_all(p);

  const std::string damage = concat_error({a, damaged}, out);
  EXPECT_NE(damage.find("checksum mismatch"), std::string::npos) << damage;
  // A stream cut short (no index) cannot be trusted to be whole.
  bytes = test::read_bytes(b);
  bytes.resize(bytes.size() - 20);
  std::ofstream(damaged, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  EXPECT_NE(concat_error({a, damaged}, out).find("index is missing or damaged"), std::string::npos);
  EXPECT_EQ(test::read_text(out), "the user's file");
  for (const fs::path& p : {a, b, out, damaged, test_path("bad.tmv")}) fs::remove(p);
}

TEST(Concat, AChunkRecordIsVersion12AndAStreamWithoutOneIsUnchanged) {
  ChunkSpec plain{0, 8};
  plain.texture = plain.record = false;
  const fs::path p = write_chunk("plain.tmv", plain);
  const fs::path golden = test_path("golden.tmv");
  test::write_stream(golden);
  EXPECT_EQ(test::read_bytes(p), test::read_bytes(golden));  // 1.0, byte for byte
  EXPECT_FALSE(StreamReader::open(p).info().chunk.has_value());
  ChunkSpec chunk = plain;
  chunk.record = true;
  chunk.input_frames = 30;
  const fs::path c = write_chunk("recorded.tmv", chunk);
  const std::vector<std::uint8_t> bytes = test::read_bytes(c);
  EXPECT_EQ(bytes[10], 2);
  // The same segments, then the 32-byte record before the index.
  const std::vector<std::uint8_t> plain_bytes = test::read_bytes(p);
  ASSERT_EQ(bytes.size(), plain_bytes.size() + 32);
  const std::size_t index_size = plain_bytes.size() - StreamReader::open(p).segments().back().offset -
                                 StreamReader::open(p).segments().back().bytes;
  EXPECT_TRUE(std::equal(bytes.begin() + 112, bytes.end() - static_cast<std::ptrdiff_t>(index_size + 32),
                         plain_bytes.begin() + 112));
  // The record's layout (docs/FORMAT.md, "Chunk record"), just before the index.
  std::uint64_t at = 0;
  std::memcpy(&at, bytes.data() + 88, 8);
  ASSERT_EQ(at, bytes.size() - index_size);
  const std::uint8_t* record = bytes.data() + at - 32;
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(record), 4), "TMCK");
  std::uint32_t fields[7];
  std::memcpy(fields, record + 4, sizeof fields);
  EXPECT_EQ(fields[0], 0u);   // first input frame
  EXPECT_EQ(fields[1], 1u);   // step
  EXPECT_EQ(fields[2], 30u);  // input frames
  EXPECT_EQ(fields[3] | fields[4] | fields[5], 0u);
  const StreamReader r = StreamReader::open(c);
  EXPECT_EQ(*r.info().chunk, (ChunkInfo{0, 1, 30}));
  EXPECT_TRUE(r.info().indexed);
  // A damaged record reads as none; the stream still decodes.
  std::vector<std::uint8_t> damaged = bytes;
  std::uint64_t index = 0;
  std::memcpy(&index, damaged.data() + 88, 8);
  damaged[index - 32 + 4] ^= 1;
  const StreamReader d = StreamReader::from_memory(damaged);
  EXPECT_FALSE(d.info().chunk.has_value());
  EXPECT_EQ(d.decode([](std::size_t, const Mesh&) {}), 8u);
  for (const fs::path& f : {p, golden, c}) fs::remove(f);
}

}  // namespace
}  // namespace tempomesh
