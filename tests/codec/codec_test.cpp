#include "tempomesh/codec/detail/bytes.h"
#include "tempomesh/codec/detail/entropy.h"
#include "tempomesh/codec/inter_coder.h"
#include "tempomesh/codec/key_coder.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/geometry.h"

#include "codec/test_streams.h"
#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <set>

namespace tempomesh {
namespace {

using codec::IVec3;

TEST(Entropy, BitsIntsAndSymbolsRoundTrip) {
  std::mt19937 rng(7);
  std::vector<unsigned> bits;
  std::vector<std::int64_t> ints;
  std::vector<unsigned> syms;
  std::geometric_distribution<int> geo(0.3);
  for (int i = 0; i < 20000; ++i) {
    bits.push_back(rng() % 10 == 0 ? 1u : 0u);
    const int g = geo(rng);
    ints.push_back(i % 997 == 0 ? (i % 2 ? 2147483647ll : -2147483647ll) : (rng() % 2 ? g : -g));
    syms.push_back(static_cast<unsigned>(rng() % 5));
  }
  codec::RangeEncoder enc;
  codec::BitModel bm;
  codec::IntModel im;
  codec::SymbolModel<3> sm;
  codec::UintModel um;
  for (std::size_t i = 0; i < bits.size(); ++i) {
    enc.bit(bm, bits[i]);
    im.encode(enc, ints[i]);
    sm.encode(enc, syms[i]);
    um.encode(enc, static_cast<std::uint32_t>(i * 7919u));
    enc.direct(static_cast<std::uint32_t>(i), 20);
  }
  const std::vector<std::uint8_t> bytes = enc.finish();
  codec::RangeDecoder dec(bytes.data(), bytes.size());
  codec::BitModel bm2;
  codec::IntModel im2;
  codec::SymbolModel<3> sm2;
  codec::UintModel um2;
  for (std::size_t i = 0; i < bits.size(); ++i) {
    ASSERT_EQ(dec.bit(bm2), bits[i]) << i;
    std::int64_t v = 0;
    ASSERT_TRUE(im2.decode(dec, v));
    ASSERT_EQ(v, ints[i]) << i;
    ASSERT_EQ(sm2.decode(dec), syms[i]) << i;
    ASSERT_EQ(um2.decode(dec), static_cast<std::uint32_t>(i * 7919u)) << i;
    ASSERT_EQ(dec.direct(20), static_cast<std::uint32_t>(i) & 0xFFFFFu) << i;
  }
  EXPECT_FALSE(dec.overrun());
  // Skewed bits cost far less than a bit each.
  codec::RangeEncoder e2;
  codec::BitModel m2;
  for (unsigned b : bits) e2.bit(m2, b);
  EXPECT_LT(e2.finish().size() * 8, bits.size() / 2);
}

/// The faces of a mesh as sets of positions (so two numberings compare).
std::multiset<std::array<std::array<double, 3>, 3>> face_set(const Mesh& m) {
  std::multiset<std::array<std::array<double, 3>, 3>> s;
  for (const Tri& t : m.faces) {
    std::array<std::array<double, 3>, 3> f{};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        f[static_cast<std::size_t>(k)][static_cast<std::size_t>(a)] =
            m.positions[t[static_cast<std::size_t>(k)]][a];
    // Rotate so the smallest corner comes first (orientation kept).
    const auto mn = std::min_element(f.begin(), f.end()) - f.begin();
    std::rotate(f.begin(), f.begin() + mn, f.end());
    s.insert(f);
  }
  return s;
}

/// Checks that `key` decodes to `mesh`'s faces (with orientation) and UVs
/// within the grids' rounding.
void expect_key_round_trip(const Mesh& mesh, double step) {
  codec::Grid3 grid;
  grid.step = step;
  grid.origin = bounding_box(mesh).min;
  const codec::KeyBlock enc = codec::encode_key(mesh, grid, codec::KeyParameters{});
  const codec::QuantizedKey dec = codec::decode_key(enc.bytes.data(), enc.bytes.size(), "test");
  ASSERT_EQ(dec.positions.size(), enc.decoded.positions.size());
  ASSERT_EQ(dec.faces, enc.decoded.faces);
  ASSERT_EQ(dec.uv_faces, enc.decoded.uv_faces);
  ASSERT_EQ(dec.faces.size(), mesh.faces.size());
  for (std::size_t i = 0; i < dec.positions.size(); ++i) {
    ASSERT_EQ(dec.positions[i], enc.decoded.positions[i]);
    EXPECT_LE((grid.point(dec.positions[i]) - mesh.positions[enc.order[i]]).cwiseAbs().maxCoeff(),
              0.5 * step + 1e-12);
  }
  // Same oriented faces: map the input through the coded order.
  Mesh a = mesh, b = codec::to_mesh(dec, dec.positions);
  for (std::size_t i = 0; i < enc.order.size(); ++i) b.positions[i] = mesh.positions[enc.order[i]];
  EXPECT_EQ(face_set(a), face_set(b));
  if (mesh.has_uvs()) {
    ASSERT_EQ(dec.uv_faces.size(), mesh.faces.size());
    // Every corner's UV within the UV grid's rounding of the input corner's.
    std::map<std::array<std::array<double, 3>, 3>, std::size_t> where;
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      std::array<std::array<double, 3>, 3> k{};
      for (int c = 0; c < 3; ++c)
        for (int x = 0; x < 3; ++x)
          k[static_cast<std::size_t>(c)][static_cast<std::size_t>(x)] =
              mesh.positions[mesh.faces[f][static_cast<std::size_t>(c)]][x];
      where[k] = f;
    }
    for (std::size_t f = 0; f < dec.faces.size(); ++f) {
      std::array<std::array<double, 3>, 3> k{};
      for (int c = 0; c < 3; ++c)
        for (int x = 0; x < 3; ++x)
          k[static_cast<std::size_t>(c)][static_cast<std::size_t>(x)] =
              b.positions[dec.faces[f][static_cast<std::size_t>(c)]][x];
      // The decoded face may start at another corner: try the three rotations.
      for (int r = 0; r < 3; ++r) {
        std::array<std::array<double, 3>, 3> kr{};
        for (int c = 0; c < 3; ++c)
          kr[static_cast<std::size_t>(c)] = k[static_cast<std::size_t>((c + r) % 3)];
        auto it = where.find(kr);
        if (it == where.end()) continue;
        for (int c = 0; c < 3; ++c) {
          const Vec2 want = mesh.uvs[mesh.uv_faces[it->second][static_cast<std::size_t>(c)]];
          const Vec2 got = dec.uv_grid.point(dec.uvs[dec.uv_faces[f][static_cast<std::size_t>((c + r) % 3)]]);
          EXPECT_LE((want - got).cwiseAbs().maxCoeff(), 0.5 * dec.uv_grid.step + 1e-12);
        }
      }
    }
  }
}

TEST(KeyCoder, ClosedMeshRoundTrip) { expect_key_round_trip(test::icosphere(3), 1e-3); }

TEST(KeyCoder, SeamsBoundariesAndComponents) {
  expect_key_round_trip(test::cube(1.0, true), 1e-3);  // UV seams
  Mesh g = test::grid(12);                             // a boundary
  g.uvs.clear();
  expect_key_round_trip(g, 1e-3);
  // Two components and a non-manifold edge (three faces on one edge).
  Mesh m = test::icosphere(2);
  const Mesh other = test::cube(0.5);
  const auto base = static_cast<std::uint32_t>(m.positions.size());
  for (const Vec3& p : other.positions) m.positions.push_back(p + Vec3(3, 0, 0));
  for (const Tri& t : other.faces) m.faces.push_back({t[0] + base, t[1] + base, t[2] + base});
  m.positions.push_back(Vec3(0, 0, 2));
  m.faces.push_back({m.faces[0][0], m.faces[0][1], static_cast<std::uint32_t>(m.positions.size() - 1)});
  expect_key_round_trip(m, 1e-3);
}

// ---------------------------------------------------------------------------
// Streams

using test::test_path;

using test::read_bytes;

/// Largest distance from a decoded vertex to the nearest vertex of `truth`.
double worst_nearest(const Mesh& decoded, const Mesh& truth) {
  double worst = 0.0;
  for (const Vec3& p : decoded.positions) {
    double best = 1e300;
    for (const Vec3& q : truth.positions) best = std::min(best, (p - q).squaredNorm());
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

std::map<std::size_t, Mesh> decode_all(const StreamReader& r, const DecodeOptions& o = {}) {
  std::map<std::size_t, Mesh> out;
  r.decode([&](std::size_t f, const Mesh& m) { out[f] = m; }, o);
  return out;
}

TEST(KeyCoder, NamesThatWouldInjectIntoDecodedFilesAreRefused) {
  // A texture name goes into the decoded MTL's map_Kd: a newline would add a
  // line ("map_Kd /etc/shadow"), an absolute or ".." path would point outside.
  Mesh sphere = test::stream_sphere();
  codec::Grid3 grid;
  grid.step = 1e-3;
  const auto message = [&](const std::string& texture, const std::string& material) {
    sphere.texture_path = texture;
    sphere.material_name = material;
    const codec::KeyBlock key = codec::encode_key(sphere, grid, codec::KeyParameters{});
    try {
      (void)codec::decode_key(key.bytes.data(), key.bytes.size(), "key");
    } catch (const DecodeError& e) {
      return std::string(e.what());
    }
    return std::string("decoded");
  };
  EXPECT_EQ(message("tex/sphere.png", "skin"), "decoded");
  EXPECT_EQ(message("a..b.png", "m"), "decoded");  // dots inside a name are fine
  EXPECT_NE(message("x.png\nmap_Kd /etc/shadow", "m").find("texture reference holds a control character"),
            std::string::npos);
  EXPECT_NE(message("x.png", "m\nKd 0 0 0").find("material name holds a control character"),
            std::string::npos);
  EXPECT_NE(message("/etc/shadow", "m").find("is absolute"), std::string::npos);
  EXPECT_NE(message("../../etc/shadow", "m").find("leaves its folder"), std::string::npos);
  EXPECT_NE(message("tex/../../x.png", "m").find("leaves its folder"), std::string::npos);
  EXPECT_NE(message("tex\\..\\x.png", "m").find("leaves its folder"), std::string::npos);
}

TEST(Stream, TextureNamedRelativeToTheStreamsFolder) {
  const auto dir = test_path("named");
  std::filesystem::create_directories(dir / "tex");
  Mesh sphere = test::stream_sphere();
  StreamWriterOptions o;
  o.tolerance = 1e-3;
  for (const auto& [texture, stored] : std::vector<std::pair<std::string, std::string>>{
           {(dir / "tex" / "a.png").string(), "tex/a.png"},  // inside the stream's folder
           {"/elsewhere/b.png", "b.png"}}) {                 // outside: its file name
    sphere.texture_path = texture;
    {
      StreamWriter w(dir / "s.tmv", o);
      w.add_key(sphere);
      w.finish();
    }
    Mesh decoded;
    StreamReader::open(dir / "s.tmv").decode([&](std::size_t, const Mesh& m) { decoded = m; });
    EXPECT_EQ(decoded.texture_path, (dir / stored).string());
  }
  sphere.texture_path = "a\nb.png";
  StreamWriter w(dir / "t.tmv", o);
  EXPECT_THROW(w.add_key(sphere), Error);
  std::filesystem::remove_all(dir);
}

TEST(Stream, EveryFrameWithinTheTolerance) {
  for (const double tol : {2e-3, 5e-4}) {
    const auto path = test_path("tol.tmv");
    const std::vector<WrittenFrame> coded = test::write_stream(path, tol);
    const StreamReader r = StreamReader::open(path);
    EXPECT_EQ(r.info().frames, test::kStreamFrames);
    EXPECT_EQ(r.info().segments, 2u);
    EXPECT_TRUE(r.info().indexed);
    EXPECT_TRUE(r.info().has_uvs);
    EXPECT_DOUBLE_EQ(r.info().tolerance, tol);
    EXPECT_EQ(r.info().units, "m");
    const auto frames = decode_all(r);
    ASSERT_EQ(frames.size(), static_cast<std::size_t>(test::kStreamFrames));
    const Mesh truth0 = test::stream_frame(0);
    for (const auto& [t, m] : frames) {
      EXPECT_EQ(m.positions.size(), truth0.positions.size());
      EXPECT_EQ(m.faces.size(), truth0.faces.size());
      EXPECT_EQ(m.uv_faces.size(), truth0.faces.size());
      // Named relative to the stream's folder, resolved there (the texture lies elsewhere: its file name).
      EXPECT_EQ(m.texture_path, (path.parent_path() / "sphere.png").string());
      EXPECT_LE(worst_nearest(m, test::stream_frame(static_cast<int>(t))), tol * (1 + 1e-9)) << "frame " << t;
      EXPECT_EQ(coded[t].key, t % test::kStreamKeyEvery == 0);
    }
    std::filesystem::remove(path);
  }
}

TEST(Stream, ALongGroupStaysWithinTheTolerance) {
  // One key and 119 inter frames of a smooth non-rigid motion (a slow twist, a
  // travelling bulge, a drift): each frame is predicted from the last decoded
  // one, and the closed loop must hold every frame within the tolerance of its
  // input however long the group (no drift).
  const Mesh key = test::stream_sphere();
  auto frame = [&](int t) {
    std::vector<Vec3> out = key.positions;
    for (Vec3& p : out) {
      const double a = 0.01 * t * p.z(), bulge = 1.0 + 0.03 * std::sin(3.0 * p.z() + 0.1 * t);
      p = Vec3((std::cos(a) * p.x() - std::sin(a) * p.y()) * bulge,
               (std::sin(a) * p.x() + std::cos(a) * p.y()) * bulge, p.z()) +
          Vec3(0.004 * t, -0.002 * t, 0.0);
    }
    return out;
  };
  constexpr int kFrames = 120;
  const double tol = 2e-3;
  const auto path = test_path("long.tmv");
  StreamWriterOptions o;
  o.tolerance = tol;
  {
    StreamWriter w(path, o);
    w.add_key(key);
    for (int t = 1; t < kFrames; ++t) {
      const WrittenFrame c = w.add_frame(frame(t));
      EXPECT_LT(c.residual_vertices, c.vertices) << "frame " << t;
      EXPECT_EQ(c.vertices, key.positions.size());
    }
    w.finish();
  }
  const StreamReader r = StreamReader::open(path);
  ASSERT_EQ(r.info().segments, 1u);
  const auto frames = decode_all(r);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(kFrames));
  for (const auto& [t, m] : frames) {
    if (t == 0) continue;
    Mesh truth = key;
    truth.positions = frame(static_cast<int>(t));
    // Vertices are 0.1 apart, 50 tolerances: the nearest is the vertex itself.
    EXPECT_LE(worst_nearest(m, truth), tol * (1 + 1e-9)) << "frame " << t;
  }
  std::filesystem::remove(path);
}

TEST(Stream, StillAndRigidlyMovingFramesCostAlmostNothing) {
  const auto path = test_path("still.tmv");
  StreamWriterOptions o;
  o.tolerance = 1e-3;
  StreamWriter w(path, o);
  const Mesh key = test::stream_sphere();
  const WrittenFrame k = w.add_key(key);
  const WrittenFrame still = w.add_frame(key.positions);
  std::vector<Vec3> moved = key.positions;
  for (Vec3& p : moved) p += Vec3(0.05, -0.02, 0.01);  // a translation the motion lattice carries
  const WrittenFrame shifted = w.add_frame(moved);
  w.finish();
  EXPECT_EQ(still.residual_vertices, 0u);
  EXPECT_LT(still.bytes * 20, k.bytes);
  // Only vertices the key left near the tolerance need a correction.
  EXPECT_LT(shifted.residual_vertices, key.positions.size() / 6);
  EXPECT_LT(shifted.bytes * 8, k.bytes);
  std::filesystem::remove(path);
}

TEST(Stream, FrameRangeDecodesOnlyItsSegments) {
  const auto path = test_path("range.tmv");
  test::write_stream(path);
  const StreamReader r = StreamReader::open(path);
  DecodeOptions o;
  o.first = 6;
  o.last = 7;
  std::vector<std::size_t> got;
  r.decode([&](std::size_t f, const Mesh&) { got.push_back(f); }, o);
  EXPECT_EQ(got, (std::vector<std::size_t>{6, 7}));
  o.first = 2;
  o.last = 3;
  got.clear();
  r.decode([&](std::size_t f, const Mesh&) { got.push_back(f); }, o);
  EXPECT_EQ(got, (std::vector<std::size_t>{2, 3}));
  std::filesystem::remove(path);
}

std::filesystem::path stream_file(const std::string& name) { return test::golden_dir() / name; }

TEST(Stream, GoldenStreamDecodes) {
  const StreamReader r = StreamReader::open(stream_file("golden_sphere.tmv"));
  EXPECT_EQ(r.info().version_major, 1);
  const auto frames = decode_all(r);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(test::kStreamFrames));
  for (const auto& [t, m] : frames)
    EXPECT_LE(worst_nearest(m, test::stream_frame(static_cast<int>(t))), test::kStreamTolerance * (1 + 1e-9))
        << t;
}

std::string open_error(const std::string& name) {
  try {
    StreamReader::open(stream_file(name));
  } catch (const DecodeError& e) {
    return e.what();
  }
  return "";
}

TEST(Stream, MustFailStreamsGiveClearErrors) {
  EXPECT_NE(open_error("fail_bad_magic.tmv").find("not a .tmv stream"), std::string::npos);
  EXPECT_NE(open_error("fail_version.tmv").find("unsupported format version 2.0"), std::string::npos);
  EXPECT_NE(open_error("fail_header_checksum.tmv").find("header damaged"), std::string::npos);
  EXPECT_NE(open_error("fail_truncated_header.tmv").find("header truncated"), std::string::npos);
  EXPECT_NE(open_error("fail_empty.tmv").find("not a .tmv stream"), std::string::npos);
  EXPECT_NE(open_error("fail_reserved_flags.tmv").find("reserved header flags set (0x00000002)"),
            std::string::npos);
  // The message names the file.
  EXPECT_NE(open_error("fail_bad_magic.tmv").find("fail_bad_magic.tmv"), std::string::npos);
}

/// Decodes with skip_damaged; returns the frames decoded and the damage reports.
std::pair<std::vector<std::size_t>, std::vector<std::string>> decode_skipping(const StreamReader& r) {
  std::vector<std::size_t> frames;
  std::vector<std::string> damage;
  DecodeOptions o;
  o.skip_damaged = true;
  r.decode([&](std::size_t f, const Mesh&) { frames.push_back(f); }, o,
           [&](const SegmentInfo&, const DecodeError& e) { damage.emplace_back(e.what()); });
  return {frames, damage};
}

TEST(Stream, DamagedSegmentsAreNamedAndSkipped) {
  {
    const StreamReader r = StreamReader::open(stream_file("damaged_segment1.tmv"));
    EXPECT_THROW(decode_all(r), DecodeError);
    const auto [frames, damage] = decode_skipping(r);
    EXPECT_EQ(frames, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
    ASSERT_EQ(damage.size(), 1u);
    EXPECT_NE(damage[0].find("segment 1 (frames 5-7)"), std::string::npos) << damage[0];
    EXPECT_NE(damage[0].find("checksum"), std::string::npos) << damage[0];
  }
  {
    const StreamReader r = StreamReader::open(stream_file("damaged_truncated.tmv"));
    EXPECT_FALSE(r.info().indexed);  // the index was cut off: segments found by scanning
    const auto [frames, damage] = decode_skipping(r);
    EXPECT_EQ(frames, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
    ASSERT_EQ(damage.size(), 1u);
    EXPECT_NE(damage[0].find("truncated"), std::string::npos) << damage[0];
  }
  for (const char* name : {"damaged_huge_counts.tmv", "damaged_vertex_count.tmv"}) {
    const StreamReader r = StreamReader::open(stream_file(name));
    const auto [frames, damage] = decode_skipping(r);
    EXPECT_EQ(frames, (std::vector<std::size_t>{5, 6, 7})) << name;
    ASSERT_EQ(damage.size(), 1u) << name;
    EXPECT_NE(damage[0].find("exceeds the limit"), std::string::npos) << damage[0];
    EXPECT_NE(damage[0].find("segment 0"), std::string::npos) << damage[0];
  }
}

TEST(Stream, NoByteFlipOrTruncationCrashes) {
  const std::vector<std::uint8_t> g = read_bytes(stream_file("golden_sphere.tmv"));
  ASSERT_GT(g.size(), 1000u);
  std::size_t errors = 0, decoded = 0;
  auto attempt = [&](std::vector<std::uint8_t> b) {
    try {
      const StreamReader r = StreamReader::from_memory(std::move(b));
      decoded += decode_skipping(r).first.size();
    } catch (const DecodeError&) {
      ++errors;
    }
  };
  for (std::size_t i = 0; i < g.size(); i += 7) {
    auto b = g;
    b[i] ^= static_cast<std::uint8_t>(1u << (i % 8));
    attempt(std::move(b));
  }
  for (std::size_t n = 0; n < g.size(); n += 13)
    attempt(std::vector<std::uint8_t>(g.begin(), g.begin() + static_cast<long>(n)));
  EXPECT_GT(errors, 0u);
  EXPECT_GT(decoded, 0u);
}

// ---------------------------------------------------------------------------
// Texture track (format 1.1): the container's side; the video itself is
// tested in tests/video and tests/pipeline.

/// Fake packets: frame f's packet is its number repeated f % 7 + 1 times.
std::vector<std::uint8_t> fake_packet(std::size_t frame) {
  return std::vector<std::uint8_t>(frame % 7 + 1, static_cast<std::uint8_t>(frame));
}

/// The sphere sequence with a texture track of fake packets.
void write_textured_stream(const std::filesystem::path& path) {
  StreamWriterOptions o;
  o.tolerance = test::kStreamTolerance;
  o.units = "m";
  o.texture_codec = kTextureCodecVp9;
  o.texture_width = 64;
  o.texture_height = 32;
  StreamWriter w(path, o);
  std::vector<std::vector<std::uint8_t>> packets;
  for (int t = 0; t < test::kStreamFrames; ++t) {
    const Mesh f = test::stream_frame(t);
    if (t % test::kStreamKeyEvery == 0) {
      if (t > 0) w.set_texture(std::move(packets));
      packets.clear();
      w.add_key(f);
    } else {
      w.add_frame(f.positions);
    }
    packets.push_back(fake_packet(static_cast<std::size_t>(t)));
  }
  w.set_texture(std::move(packets));
  w.finish();
}

TEST(Stream, TextureTrackRoundTripAndVersion) {
  const auto path = test_path("textured.tmv");
  write_textured_stream(path);
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  EXPECT_EQ(bytes[10], 1);  // version 1.1
  const StreamReader r = StreamReader::open(path);
  ASSERT_TRUE(r.info().has_texture());
  EXPECT_EQ(r.info().version_minor, 1);
  EXPECT_EQ(r.info().texture.codec, kTextureCodecVp9);
  EXPECT_EQ(r.info().texture.width, 64);
  EXPECT_EQ(r.info().texture.height, 32);
  std::uint64_t texture_bytes = 0;
  for (std::size_t i = 0; i < r.segments().size(); ++i) {
    const SegmentInfo& s = r.segments()[i];
    const SegmentTexture t = r.segment_texture(i);
    ASSERT_EQ(t.packets.size(), s.frames);
    std::uint64_t block = 8;
    for (std::size_t k = 0; k < t.packets.size(); ++k) {
      EXPECT_EQ(t.packets[k], fake_packet(s.first_frame + k));
      block += 4 + t.packets[k].size();
    }
    EXPECT_EQ(s.bytes - s.texture_offset, block);
    texture_bytes += block;
  }
  EXPECT_EQ(r.info().texture.bytes, texture_bytes);
  // The geometry decodes as without the track.
  const auto frames = decode_all(r);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(test::kStreamFrames));
  for (const auto& [t, m] : frames)
    EXPECT_LE(worst_nearest(m, test::stream_frame(static_cast<int>(t))), test::kStreamTolerance * (1 + 1e-9));
  // Without the index (cut off), scanning finds the segments and their textures.
  const std::vector<std::uint8_t> cut(
      bytes.begin(),
      bytes.begin() + static_cast<long>(r.segments().back().offset + r.segments().back().bytes));
  const StreamReader scanned = StreamReader::from_memory(cut);
  EXPECT_FALSE(scanned.info().indexed);
  ASSERT_TRUE(scanned.info().has_texture());
  EXPECT_EQ(scanned.info().texture.width, 64);
  EXPECT_EQ(scanned.segment_texture(1).packets.size(), r.segments()[1].frames);
  std::filesystem::remove(path);
}

TEST(Stream, EverySegmentSplitsIntoAGeometryStreamAndATextureFile) {
  // The files of a packaged stream: each segment's geometry as a stream of its
  // own (frames from 0) that decodes to the same meshes, and its texture block.
  const auto path = test_path("split.tmv");
  write_textured_stream(path);
  const StreamReader r = StreamReader::open(path);
  const auto whole = decode_all(r);
  for (std::size_t i = 0; i < r.segments().size(); ++i) {
    const SegmentInfo& s = r.segments()[i];
    const Vec3 lo(-1, -2, -3), hi(4, 5, 6);
    const SegmentFiles files = r.segment_files(i, lo, hi);
    const StreamReader g = StreamReader::from_memory(files.geometry, "group");
    EXPECT_TRUE(g.info().indexed);
    EXPECT_FALSE(g.info().has_texture());
    EXPECT_EQ(g.info().version_minor, 0);
    EXPECT_EQ(g.info().frames, s.frames);
    EXPECT_EQ(g.info().bbox_min, lo);
    EXPECT_EQ(g.info().bbox_max, hi);
    EXPECT_EQ(g.info().tolerance, r.info().tolerance);
    ASSERT_EQ(g.segments().size(), 1u);
    std::size_t n = 0;
    g.decode([&](std::size_t f, const Mesh& m) {
      const Mesh& expected = whole.at(s.first_frame + f);
      EXPECT_EQ(m.positions, expected.positions) << "segment " << i << " frame " << f;
      EXPECT_EQ(m.faces, expected.faces);
      ++n;
    });
    EXPECT_EQ(n, s.frames);
    const SegmentTexture t = parse_texture_block(files.texture.data(), files.texture.size(), s.first_frame,
                                                 s.frames, "texture file");
    EXPECT_EQ(t.packets, r.segment_texture(i).packets);
    // A damaged texture file is named; one frame too many is refused.
    EXPECT_THROW((void)parse_texture_block(files.texture.data(), files.texture.size() - 1, 0, s.frames, "t"),
                 DecodeError);
    EXPECT_THROW((void)parse_texture_block(files.texture.data(), files.texture.size(), 0, s.frames + 1, "t"),
                 DecodeError);
  }
  // Without a texture track: the texture part is empty.
  const auto plain = test_path("split_plain.tmv");
  test::write_stream(plain);
  const StreamReader p = StreamReader::open(plain);
  EXPECT_TRUE(p.segment_files(0, Vec3::Zero(), Vec3::Ones()).texture.empty());
  std::filesystem::remove(path);
  std::filesystem::remove(plain);
}

TEST(Stream, AStreamWithoutATextureTrackIsVersion10) {
  const auto path = test_path("plain.tmv");
  test::write_stream(path);
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  EXPECT_EQ(bytes[10], 0);
  const StreamReader r = StreamReader::open(path);
  EXPECT_FALSE(r.info().has_texture());
  EXPECT_THROW((void)r.segment_texture(0), DecodeError);
  std::filesystem::remove(path);
}

TEST(Stream, TextureTrackWriterRefusesMissingPackets) {
  const auto path = test_path("missing.tmv");
  StreamWriterOptions o;
  o.tolerance = 1e-3;
  o.texture_codec = kTextureCodecAv1;
  o.texture_width = o.texture_height = 16;
  {
    StreamWriter w(path, o);
    w.add_key(test::stream_frame(0));
    w.add_frame(test::stream_frame(1).positions);
    w.set_texture({fake_packet(0)});  // one packet for two frames
    EXPECT_THROW(w.finish(), Error);
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  o.texture_codec = 9;
  EXPECT_THROW(StreamWriter(path, o), Error);
  StreamWriterOptions plain;
  plain.tolerance = 1e-3;
  StreamWriter w(path, plain);
  w.add_key(test::stream_frame(0));
  EXPECT_THROW(w.set_texture({fake_packet(0)}), Error);
}

TEST(Stream, DamagedTextureBlocksAreDecodeErrors) {
  const auto path = test_path("damaged_texture.tmv");
  write_textured_stream(path);
  const std::vector<std::uint8_t> good = read_bytes(path);
  std::filesystem::remove(path);
  const StreamReader r = StreamReader::from_memory(good);
  const SegmentInfo s = r.segments()[0];
  // Rewrites a byte of segment 0's texture block and fixes the payload's checksum,
  // so that the texture parser itself must catch it.
  auto damaged = [&](std::size_t at, std::uint8_t value) {
    std::vector<std::uint8_t> b = good;
    b[s.offset + s.texture_offset + at] = value;
    const std::uint32_t crc = codec::crc32(b.data() + s.offset + 28, s.bytes - 28);
    for (int k = 0; k < 4; ++k)
      b[s.offset + 20 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
    const std::uint32_t hcrc = codec::crc32(b.data() + s.offset, 24);
    for (int k = 0; k < 4; ++k)
      b[s.offset + 24 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(hcrc >> (8 * k));
    return StreamReader::from_memory(std::move(b));
  };
  auto message = [&](std::size_t at, std::uint8_t value) -> std::string {
    try {
      (void)damaged(at, value).segment_texture(0);
    } catch (const DecodeError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(0, 7).find("unknown codec 7"), std::string::npos);
  EXPECT_NE(message(1, 1).find("reserved"), std::string::npos);
  EXPECT_NE(message(3, 0x40).find("a picture of"), std::string::npos);  // width 16 K + 64
  EXPECT_NE(message(8, 0xFF).find("packet of frame 0"), std::string::npos);
  EXPECT_NE(message(8, 0).find("packet of frame 0"), std::string::npos);  // an empty packet
  // The geometry of the same segment still decodes (the texture is checked on its own).
  EXPECT_EQ(decode_all(damaged(0, 7)).size(), static_cast<std::size_t>(test::kStreamFrames));
}

// ---------------------------------------------------------------------------
// Sound track (format 1.3): the container's side; Opus itself is tested in tests/audio.

/// Fake sound of a segment: `frames` frames of 1600 samples (30 fps), one packet per 960
/// samples beyond a skip of 1272, each holding its segment's first frame.
SegmentSound fake_sound(std::uint32_t first_frame, std::uint32_t frames, int channels) {
  SegmentSound s;
  s.codec = kSoundCodecOpus;
  s.channels = channels;
  s.rate = kSoundRate;
  s.first_sample = std::uint64_t{first_frame} * 1600;
  s.samples = frames * 1600;
  s.skip = 1272;
  for (std::uint32_t k = 0; k * 960 < s.skip + s.samples; ++k)
    s.packets.push_back(std::vector<std::uint8_t>(k % 5 + 3, static_cast<std::uint8_t>(first_frame + k)));
  return s;
}

/// The sphere sequence, with a sound track of fake packets when `channels` > 0.
void write_sound_stream(const std::filesystem::path& path, int channels) {
  StreamWriterOptions o;
  o.tolerance = test::kStreamTolerance;
  o.units = "m";
  o.sound_channels = channels;
  StreamWriter w(path, o);
  for (int t = 0; t < test::kStreamFrames; ++t) {
    const Mesh f = test::stream_frame(t);
    if (t % test::kStreamKeyEvery == 0) {
      w.add_key(f);
      const int frames = std::min(test::kStreamKeyEvery, test::kStreamFrames - t);
      if (channels > 0)
        w.set_sound(fake_sound(static_cast<std::uint32_t>(t), static_cast<std::uint32_t>(frames), channels));
    } else {
      w.add_frame(f.positions);
    }
  }
  w.finish();
}

TEST(Stream, SoundTrackRoundTripVersionAndWhatOlderReadersSee) {
  const auto path = test_path("sound.tmv"), plain = test_path("plain.tmv");
  write_sound_stream(path, 2);
  write_sound_stream(plain, 0);
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  EXPECT_EQ(bytes[10], 3);              // version 1.3
  EXPECT_EQ(read_bytes(plain)[10], 0);  // without it, 1.0 as before
  const StreamReader r = StreamReader::open(path);
  ASSERT_TRUE(r.info().has_sound());
  EXPECT_EQ(r.info().sound.channels, 2);
  EXPECT_EQ(r.info().sound.rate, kSoundRate);
  EXPECT_EQ(r.info().sound.samples, std::uint64_t{test::kStreamFrames} * 1600);
  std::uint64_t sound_bytes = 0;
  for (std::size_t i = 0; i < r.segments().size(); ++i) {
    const SegmentInfo& s = r.segments()[i];
    const SegmentSound got = r.segment_sound(i);
    const SegmentSound want = fake_sound(s.first_frame, s.frames, 2);
    EXPECT_EQ(got.packets, want.packets);
    EXPECT_EQ(got.first_sample, want.first_sample);
    EXPECT_EQ(got.samples, want.samples);
    EXPECT_EQ(got.skip, want.skip);
    EXPECT_EQ(s.sound_bytes,
              sound_block_bytes(want, static_cast<std::uint32_t>(i), s.first_frame, s.frames).size());
    sound_bytes += s.sound_bytes;
  }
  EXPECT_EQ(r.info().sound.bytes, sound_bytes);
  // The geometry decodes as the stream without sound does, bit for bit, and the segments
  // (what the index names) are the plain stream's bytes.
  const StreamReader p = StreamReader::open(plain);
  const auto frames = decode_all(r), plain_frames = decode_all(p);
  ASSERT_EQ(frames.size(), plain_frames.size());
  for (const auto& [t, m] : frames) EXPECT_EQ(m.positions, plain_frames.at(t).positions);
  for (std::size_t i = 0; i < r.segments().size(); ++i) EXPECT_EQ(r.segment_bytes(i), p.segment_bytes(i));
  // An older reader: the same bytes said to be 1.2 (header checksum made anew) read as a
  // stream without sound, every frame decoding, by the index and by scanning.
  std::vector<std::uint8_t> older = bytes;
  older[10] = 2;
  const std::uint32_t crc = codec::crc32(older.data(), 108);
  for (int k = 0; k < 4; ++k) older[108 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
  const StreamReader o = StreamReader::from_memory(older);
  EXPECT_FALSE(o.info().has_sound());
  EXPECT_TRUE(o.info().indexed);
  EXPECT_EQ(decode_all(o).size(), frames.size());
  const std::uint64_t end =
      r.segments().back().offset + r.segments().back().bytes + r.segments().back().sound_bytes;
  std::vector<std::uint8_t> older_cut(older.begin(), older.begin() + static_cast<long>(end));
  const StreamReader os = StreamReader::from_memory(older_cut);
  EXPECT_FALSE(os.info().indexed);
  EXPECT_EQ(os.segments().size(), r.segments().size());
  EXPECT_EQ(decode_all(os).size(), frames.size());
  // Scanning a 1.3 stream (index cut off) finds the sound after each segment.
  const StreamReader scanned = StreamReader::from_memory(
      std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + static_cast<long>(end)));
  EXPECT_FALSE(scanned.info().indexed);
  ASSERT_TRUE(scanned.info().has_sound());
  EXPECT_EQ(scanned.info().sound.samples, r.info().sound.samples);
  EXPECT_EQ(scanned.segment_sound(1).packets, r.segment_sound(1).packets);
  std::filesystem::remove(path);
  std::filesystem::remove(plain);
}

TEST(Stream, DamagedSoundIsTheSoundsErrorNotTheFrames) {
  const auto path = test_path("sound_damaged.tmv");
  write_sound_stream(path, 1);
  std::vector<std::uint8_t> bytes = read_bytes(path);
  const StreamReader r = StreamReader::open(path);
  const SegmentInfo& s1 = r.segments()[1];
  // A byte of segment 1's sound payload flipped: its checksum fails; its frames decode.
  std::vector<std::uint8_t> payload = bytes;
  payload[s1.offset + s1.bytes + kSoundBlockHeaderSize + 20] ^= 0x40;
  const StreamReader a = StreamReader::from_memory(payload);
  EXPECT_THROW((void)a.segment_sound(1), DecodeError);
  EXPECT_NO_THROW((void)a.segment_sound(0));
  EXPECT_EQ(decode_all(a).size(), static_cast<std::size_t>(test::kStreamFrames));
  // Its header damaged: the block is not found (missing), the rest as before.
  std::vector<std::uint8_t> header = bytes;
  header[s1.offset + s1.bytes + 6] ^= 0x01;
  const StreamReader b = StreamReader::from_memory(header);
  EXPECT_EQ(b.segments()[1].sound_bytes, 0u);
  try {
    (void)b.segment_sound(1);
    ADD_FAILURE() << "a missing sound block was read";
  } catch (const DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("segment 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(b.info().sound.samples, r.info().sound.samples - r.segments()[1].sound_samples);
  // Every truncation and every byte flipped in a sound block: an error or the sound, never a crash.
  const std::uint64_t at = s1.offset + s1.bytes;
  for (std::uint64_t k = 0; k < s1.sound_bytes; ++k) {
    std::vector<std::uint8_t> flipped = bytes;
    flipped[at + k] ^= 0xA5;
    try {
      const StreamReader f = StreamReader::from_memory(flipped);
      (void)f.segment_sound(1);
    } catch (const DecodeError&) {
    }
  }
  std::filesystem::remove(path);
}

TEST(Stream, ASoundBlockThatIsNotItsFramesSpanIsMissing) {
  // A block whose samples are not its frames' time span (here 10 more than 1600 a frame at 30
  // fps) is not taken: what a decoder allocates is bounded by the frames, not by the block.
  const auto path = test_path("sound_span.tmv");
  StreamWriterOptions o;
  o.tolerance = test::kStreamTolerance;
  o.sound_channels = 1;
  StreamWriter w(path, o);
  w.add_key(test::stream_frame(0));
  SegmentSound s = fake_sound(0, 1, 1);
  s.samples += 10;
  s.packets.push_back({1, 2, 3});
  w.set_sound(s);
  w.add_key(test::stream_frame(1));
  SegmentSound next = fake_sound(1, 1, 1);
  next.first_sample = s.samples;
  w.set_sound(next);
  w.finish();
  const StreamReader r = StreamReader::open(path);
  ASSERT_TRUE(r.info().has_sound());
  EXPECT_EQ(r.segments()[0].sound_bytes, 0u);
  EXPECT_GT(r.segments()[1].sound_bytes, 0u);
  EXPECT_THROW((void)r.segment_sound(0), DecodeError);
  EXPECT_EQ(r.segment_sound(1).samples, 1600u);
  std::filesystem::remove(path);
}

TEST(Stream, SoundTrackWriterRefusesMissingOrMisplacedSound) {
  const auto path = test_path("sound_refused.tmv");
  StreamWriterOptions o;
  o.tolerance = test::kStreamTolerance;
  o.sound_channels = 1;
  {
    StreamWriter w(path, o);
    w.add_key(test::stream_frame(0));
    EXPECT_THROW(w.finish(), Error);  // no sound for the segment
  }
  {
    StreamWriter w(path, o);
    w.add_key(test::stream_frame(0));
    EXPECT_THROW(w.set_sound(fake_sound(1, 1, 1)), Error);  // starts at 1600, not 0
    EXPECT_THROW(w.set_sound(fake_sound(0, 1, 2)), Error);  // two channels in a mono track
  }
  o.sound_channels = 0;
  {
    StreamWriter w(path, o);
    w.add_key(test::stream_frame(0));
    EXPECT_THROW(w.set_sound(fake_sound(0, 1, 1)), Error);  // no track
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Stream, GarbageIntoTheFrameDecodersIsRejected) {
  // Past the checksums: the coders themselves must reject or survive garbage.
  std::mt19937 rng(3);
  const Mesh sphere = test::stream_sphere();
  codec::Grid3 grid;
  grid.step = 1e-3;
  codec::KeyParameters kc;
  kc.quant = 4;
  kc.lattice_shift = 7;
  const codec::KeyBlock key = codec::encode_key(sphere, grid, kc);
  std::size_t rejected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> junk(static_cast<std::size_t>(rng() % 400));
    for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
    try {
      codec::decode_key(junk.data(), junk.size(), "junk key");
    } catch (const DecodeError& e) {
      ++rejected;
      EXPECT_NE(std::string(e.what()).find("junk key"), std::string::npos);
    }
    // A valid key block with its tail replaced.
    std::vector<std::uint8_t> k = key.bytes;
    for (std::size_t i = k.size() / 2; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(rng());
    try {
      codec::decode_key(k.data(), k.size(), "key");
    } catch (const DecodeError&) {
      ++rejected;
    }
    codec::InterDecoder inter(key.decoded);
    try {
      inter.decode(junk.data(), junk.size(), "junk frame");
    } catch (const DecodeError&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 300u);
}

}  // namespace
}  // namespace tempomesh
