// What the inter-frame encoder and decoder share (docs/FORMAT.md, "Frame
// block"): the lattice's integer weights, the models, the per-vertex loop run
// in both directions, and the state built from the key. Private to the codec
// (not installed).
#pragma once

#include "tempomesh/codec/detail/coder.h"
#include "tempomesh/codec/key_coder.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace tempomesh::codec {

inline constexpr int kWeightBits = 10;  // per axis; a corner's weight has 3 * kWeightBits bits
inline constexpr std::int64_t kWeightOne = std::int64_t{1} << (3 * kWeightBits);
inline constexpr std::int64_t kMaxLatticeValue = std::int64_t{1} << 30;

/// The trilinear weights of a cell's eight corners for a point at `frac`
/// (units of 2^-kWeightBits of the cell, per axis): corner c takes the upper
/// side on axis a where bit a of c is set. They sum to kWeightOne.
inline std::array<std::int32_t, 8> corner_weights(const std::array<std::int64_t, 3>& frac) {
  std::array<std::int32_t, 8> w{};
  for (unsigned c = 0; c < 8; ++c) {
    std::int64_t p = 1;
    for (std::size_t a = 0; a < 3; ++a)
      p *= ((c >> a) & 1u) ? frac[a] : (std::int64_t{1} << kWeightBits) - frac[a];
    w[c] = static_cast<std::int32_t>(p);
  }
  return w;
}

/// div_round(s, 2^30) without a division (halves away from zero).
inline std::int64_t round_weighted(std::int64_t s) {
  const std::int64_t m = ((s < 0 ? -s : s) + (kWeightOne >> 1)) >> (3 * kWeightBits);
  return s < 0 ? -m : m;
}

/// ceil(2^32 / k) for k <= 32: floor(x * r_k / 2^32) = floor(x / k) while the
/// reciprocal's excess x (r_k k - 2^32) / (k 2^32) < x / 2^32 stays below 1 / k,
/// that is for x < 2^32 / k, so for every x < 2^26.
inline constexpr std::array<std::uint64_t, 33> kReciprocal = [] {
  std::array<std::uint64_t, 33> r{};
  for (std::uint64_t d = 1; d <= 32; ++d) r[d] = ((std::uint64_t{1} << 32) + d - 1) / d;
  return r;
}();
inline constexpr std::uint64_t kReciprocalLimit = std::uint64_t{1} << 26;

constexpr bool reciprocals_exact() {
  for (std::uint64_t k = 1; k <= 32; ++k)
    for (std::uint64_t i = 0; i < 512; ++i)
      for (const std::uint64_t x : {i, kReciprocalLimit - 1 - i})
        if (((x * kReciprocal[k]) >> 32) != x / k) return false;
  return true;
}
static_assert(reciprocals_exact());

/// div_round(s, k) for the small positive k of a neighbour count: by the
/// reciprocal where |s| + k / 2 < 2^26 and k <= 32, else by division.
inline std::int64_t div_round_small(std::int64_t s, std::int64_t k) {
  const std::uint64_t x = static_cast<std::uint64_t>(s < 0 ? -s : s) + static_cast<std::uint64_t>(k / 2);
  if (k > 32 || x >= kReciprocalLimit) return div_round(s, k);
  const auto q = static_cast<std::int64_t>((x * kReciprocal[static_cast<std::size_t>(k)]) >> 32);
  return s < 0 ? -q : q;
}

struct InterModels {
  std::array<BitModel, 4> moved;                 // context: earlier neighbours that moved (0, 1, 2+; 3: none)
  std::array<std::array<IntModel, 3>, 3> value;  // [axis][context: neighbours' residual size]
  std::array<IntModel, 3> lattice;               // change of a lattice corner's motion since the last frame
};

/// The per-vertex loop of an inter frame, both directions. The prediction is
/// the previous decoded position plus the lattice motion `lat`, and with
/// predictor 1 also the mean deviation of the already-decoded neighbours from
/// their lattice motion (`dev`: decoded - previous - lattice motion, kept as
/// the loop goes). The encoder leaves a coordinate uncorrected within
/// `dead_zone` of its target and otherwise rounds target - prediction to
/// `quant` units. False when a value leaves the format's range.
template <bool Encode>
bool inter_pass(Coder<Encode>& c, InterModels& models, int predictor, std::int64_t quant,
                std::int64_t dead_zone, const std::vector<std::uint32_t>& start,
                const std::vector<std::uint32_t>& nbrs, const std::vector<IVec3>& prev,
                const std::vector<IVec3>& lat, const std::vector<IVec3>* target, std::vector<IVec3>& cur,
                std::vector<std::uint8_t>& moved, std::vector<IVec3>& residual, std::vector<IVec3>& dev) {
  const std::size_t n = prev.size();
  dev.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    const std::uint32_t b = start[v], e = start[v + 1];
    const std::int64_t k = e - b;
    unsigned nmoved = 0;
    std::array<std::int64_t, 3> pred{}, mean{};
    if (predictor == 1) {
      std::int64_t s0 = 0, s1 = 0, s2 = 0;
      for (std::uint32_t j = b; j < e; ++j) {
        const std::uint32_t w = nbrs[j];
        nmoved += moved[w];
        s0 += dev[w][0];
        s1 += dev[w][1];
        s2 += dev[w][2];
      }
      if (k > 0) mean = {div_round_small(s0, k), div_round_small(s1, k), div_round_small(s2, k)};
    } else {
      for (std::uint32_t j = b; j < e; ++j) nmoved += moved[nbrs[j]];
    }
    for (std::size_t i = 0; i < 3; ++i) pred[i] = std::int64_t{prev[v][i]} + lat[v][i] + mean[i];
    const unsigned mctx = k == 0 ? 3u : std::min(nmoved, 2u);
    unsigned any = 0;
    std::array<std::int64_t, 3> r{};
    if constexpr (Encode) {
      for (std::size_t i = 0; i < 3; ++i) {
        const std::int64_t err = std::int64_t{(*target)[v][i]} - pred[i];
        r[i] = (err < 0 ? -err : err) <= dead_zone ? 0 : div_round(err, quant);
      }
      any = (r[0] | r[1] | r[2]) != 0 ? 1u : 0u;
    }
    c.bit(models.moved[mctx], any);
    moved[v] = static_cast<std::uint8_t>(any);
    if (any) {
      std::array<std::int64_t, 3> rsize{};
      if (nmoved > 0)
        for (std::uint32_t j = b; j < e; ++j) {
          const IVec3& rw = residual[nbrs[j]];
          for (std::size_t i = 0; i < 3; ++i) rsize[i] += rw[i] < 0 ? -std::int64_t{rw[i]} : rw[i];
        }
      for (std::size_t i = 0; i < 3; ++i) {
        const unsigned ctx = rsize[i] == 0 ? 0u : rsize[i] <= k ? 1u : 2u;
        if (!c.sint(models.value[i][ctx], r[i])) return false;
        if (r[i] < -kMaxCoordinate || r[i] > kMaxCoordinate) return false;
      }
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const std::int64_t value = pred[i] + r[i] * quant;
      if (value < -kMaxCoordinate || value > kMaxCoordinate) return false;
      cur[v][i] = static_cast<std::int32_t>(value);
      residual[v][i] = static_cast<std::int32_t>(r[i]);
      if (predictor == 1) dev[v][i] = static_cast<std::int32_t>(mean[i] + r[i] * quant);
    }
  }
  return true;
}

/// What encoder and decoder of one segment's inter frames share: the key's
/// earlier-neighbour lists, the motion lattice's layout, the lattice motion of
/// the last frame and its blend at the vertices, and the last decoded frame.
/// Built from the key (throws DecodeError when its lattice is too large).
struct InterState {
  explicit InterState(const QuantizedKey& key);

  /// Blends the corners' motion `corners` (lattice units, coded order) into
  /// `vertex_motion` (grid units per vertex).
  void blend_lattice(const std::vector<IVec3>& corners);

  std::int64_t quant = 1;  // residual step, grid units
  std::uint32_t lattice_shift = 0;
  std::int64_t lattice_unit = 1;               // grid units per lattice motion unit
  std::vector<std::uint32_t> nbr_start, nbrs;  // earlier neighbours (index < vertex), CSR
  std::vector<Tri> faces;
  std::vector<IVec3> prev;                 // the last frame coded or decoded
  std::vector<IVec3> next, residual, dev;  // the decoder's scratch, reused frame to frame
  std::vector<std::uint8_t> moved;
  // The motion lattice: its corners' positions in the dense box (ascending;
  // the coded order), the box's size, each vertex's cell (the dense position
  // of its lowest corner) and its eight corners' weights, the offsets of a
  // cell's corners, the corners' motion of the last frame (lattice units,
  // coded order), the motion being blended laid out in the dense box (grid
  // units), and its blend at every vertex (grid units).
  std::vector<std::uint64_t> corner_pos;
  std::array<std::int64_t, 3> lattice_dim{};
  std::vector<std::uint32_t> cell;
  std::vector<std::array<std::int32_t, 8>> weight;
  std::array<std::uint32_t, 8> corner_offset{};
  std::vector<IVec3> corner_motion, dense, vertex_motion;
};

}  // namespace tempomesh::codec
