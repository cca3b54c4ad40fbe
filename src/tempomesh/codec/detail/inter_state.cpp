#include "tempomesh/codec/detail/inter_state.h"

#include "tempomesh/core/error.h"

#include <limits>

namespace tempomesh::codec {

InterState::InterState(const QuantizedKey& key)
    : quant(key.residual_step), lattice_shift(key.lattice_shift), faces(key.faces), prev(key.positions) {
  const std::size_t n = key.positions.size();
  // Earlier neighbours (index < vertex) by counting sort, then deduplicated per vertex.
  std::vector<std::uint32_t> count(n + 1, 0);
  for (const Tri& t : key.faces)
    for (std::size_t k = 0; k < 3; ++k) ++count[std::max(t[k], t[(k + 1) % 3]) + 1];
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  std::vector<std::uint32_t> all(count[n]);
  {
    std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
    for (const Tri& t : key.faces)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::uint32_t a = t[k], b = t[(k + 1) % 3];
        all[fill[std::max(a, b)]++] = std::min(a, b);
      }
  }
  nbr_start.assign(n + 1, 0);
  nbrs.clear();
  nbrs.reserve(all.size() / 2 + n);
  for (std::size_t v = 0; v < n; ++v) {
    const auto first = all.begin() + count[v], last = all.begin() + count[v + 1];
    std::sort(first, last);
    nbrs.insert(nbrs.end(), first, std::unique(first, last));
    nbr_start[v + 1] = static_cast<std::uint32_t>(nbrs.size());
  }

  // The lattice: cells of 2^shift grid units over the key; each vertex moves
  // with the trilinear blend of its cell's eight corners. Corners are numbered
  // in the order of a dense scan of the lattice's box (x fastest).
  lattice_unit = std::max<std::int64_t>(1, std::int64_t{key.quant} / 4);
  vertex_motion.assign(n, IVec3{});
  if (lattice_shift == 0 || n == 0) return;
  const int sh = static_cast<int>(lattice_shift);
  std::array<std::int64_t, 3> lo{}, hi{};
  lo.fill(std::numeric_limits<std::int64_t>::max());
  hi.fill(std::numeric_limits<std::int64_t>::min());
  for (const IVec3& p : key.positions)
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], std::int64_t{p[a]} >> sh);
      hi[a] = std::max(hi[a], std::int64_t{p[a]} >> sh);
    }
  std::array<std::int64_t, 3> dim{};
  std::int64_t cells = 1;
  for (std::size_t a = 0; a < 3; ++a) {
    dim[a] = hi[a] - lo[a] + 2;  // corners per axis
    cells *= dim[a];
    if (cells > (std::int64_t{1} << 22)) throw DecodeError("inter frame coder: motion lattice too large");
  }
  std::vector<std::uint32_t> index(static_cast<std::size_t>(cells), kNone);
  for (unsigned c = 0; c < 8; ++c)
    corner_offset[c] =
        static_cast<std::uint32_t>((c & 1u) + dim[0] * (((c >> 1) & 1u) + dim[1] * ((c >> 2) & 1u)));
  cell.resize(n);
  weight.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    std::array<std::int64_t, 3> lowest{}, frac{};
    for (std::size_t a = 0; a < 3; ++a) {
      const std::int64_t x = key.positions[v][a];
      lowest[a] = (x >> sh) - lo[a];
      frac[a] = ((x - ((x >> sh) << sh)) << kWeightBits) >> sh;
    }
    weight[v] = corner_weights(frac);
    cell[v] = static_cast<std::uint32_t>(lowest[0] + dim[0] * (lowest[1] + dim[1] * lowest[2]));
    for (const std::uint32_t off : corner_offset) index[cell[v] + off] = 0;
  }
  std::uint32_t corners = 0;
  corner_pos.clear();
  for (std::size_t at = 0; at < index.size(); ++at)
    if (index[at] == 0) {
      index[at] = corners++;
      corner_pos.push_back(static_cast<std::uint64_t>(at));
    }
  lattice_dim = dim;
  corner_motion.assign(corners, IVec3{});
  dense.assign(index.size(), IVec3{});
}

void InterState::blend_lattice(const std::vector<IVec3>& corners) {
  if (cell.empty()) return;
  // |motion| <= kMaxLatticeValue / unit, so motion * unit fits 32 bits.
  for (std::size_t i = 0; i < corners.size(); ++i)
    for (std::size_t a = 0; a < 3; ++a)
      dense[corner_pos[i]][a] = static_cast<std::int32_t>(std::int64_t{corners[i][a]} * lattice_unit);
  for (std::size_t v = 0; v < vertex_motion.size(); ++v) {
    const std::array<std::int32_t, 8>& w = weight[v];
    const IVec3* base = dense.data() + cell[v];
    std::int64_t s0 = 0, s1 = 0, s2 = 0;
    for (unsigned c = 0; c < 8; ++c) {
      const IVec3& m = base[corner_offset[c]];
      s0 += std::int64_t{w[c]} * m[0];
      s1 += std::int64_t{w[c]} * m[1];
      s2 += std::int64_t{w[c]} * m[2];
    }
    vertex_motion[v] = {static_cast<std::int32_t>(round_weighted(s0)),
                        static_cast<std::int32_t>(round_weighted(s1)),
                        static_cast<std::int32_t>(round_weighted(s2))};
  }
}

}  // namespace tempomesh::codec
