#include "tempomesh/codec/entropy.h"
#include "tempomesh/codec/mesh_coder.h"
#include "tempomesh/codec/stream.h"
#include "tempomesh/core/geometry.h"

#include "support/shapes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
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
      for (int a = 0; a < 3; ++a) f[static_cast<std::size_t>(k)][static_cast<std::size_t>(a)] = m.positions[t[static_cast<std::size_t>(k)]][a];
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
  const codec::KeyEncoding enc = codec::encode_key(mesh, grid, codec::KeyCoding{});
  const codec::KeyFrame dec = codec::decode_key(enc.bytes.data(), enc.bytes.size(), "test");
  ASSERT_EQ(dec.positions.size(), enc.decoded.positions.size());
  ASSERT_EQ(dec.faces, enc.decoded.faces);
  ASSERT_EQ(dec.uv_faces, enc.decoded.uv_faces);
  ASSERT_EQ(dec.faces.size(), mesh.faces.size());
  for (std::size_t i = 0; i < dec.positions.size(); ++i) {
    ASSERT_EQ(dec.positions[i], enc.decoded.positions[i]);
    EXPECT_LE((grid.point(dec.positions[i]) - mesh.positions[enc.order[i]]).cwiseAbs().maxCoeff(), 0.5 * step + 1e-12);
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
        for (int x = 0; x < 3; ++x) k[static_cast<std::size_t>(c)][static_cast<std::size_t>(x)] = mesh.positions[mesh.faces[f][static_cast<std::size_t>(c)]][x];
      where[k] = f;
    }
    for (std::size_t f = 0; f < dec.faces.size(); ++f) {
      std::array<std::array<double, 3>, 3> k{};
      for (int c = 0; c < 3; ++c)
        for (int x = 0; x < 3; ++x) k[static_cast<std::size_t>(c)][static_cast<std::size_t>(x)] = b.positions[dec.faces[f][static_cast<std::size_t>(c)]][x];
      // The decoded face may start at another corner: try the three rotations.
      for (int r = 0; r < 3; ++r) {
        std::array<std::array<double, 3>, 3> kr{};
        for (int c = 0; c < 3; ++c) kr[static_cast<std::size_t>(c)] = k[static_cast<std::size_t>((c + r) % 3)];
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
  Mesh g = test::grid(12);                              // a boundary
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

}  // namespace
}  // namespace tempomesh
