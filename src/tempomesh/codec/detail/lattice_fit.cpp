#include "tempomesh/codec/detail/lattice_fit.h"

#include <algorithm>
#include <cmath>

namespace tempomesh::codec {

LatticeFit::LatticeFit(const InterState& s) {
  const std::size_t nc = s.corner_pos.size(), n = s.prev.size();
  {
    // Each vertex's corners in the coded order, and their weights.
    std::vector<std::uint32_t> index(s.dense.size(), kNone);
    for (std::size_t i = 0; i < nc; ++i) index[s.corner_pos[i]] = static_cast<std::uint32_t>(i);
    corner.resize(n);
    weight.resize(n);
    for (std::size_t v = 0; v < n; ++v)
      for (unsigned c = 0; c < 8; ++c) {
        corner[v][c] = index[s.cell[v] + s.corner_offset[c]];
        weight[v][c] = static_cast<double>(s.weight[v][c]) / static_cast<double>(kWeightOne);
      }
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(64 * n + 7 * nc);
    for (std::size_t v = 0; v < n; ++v)
      for (unsigned a = 0; a < 8; ++a)
        for (unsigned b = 0; b < 8; ++b)
          t.emplace_back(static_cast<int>(corner[v][a]), static_cast<int>(corner[v][b]),
                         weight[v][a] * weight[v][b]);
    // Smoothness between lattice neighbours (holds corners few vertices see).
    constexpr double lambda = 0.05;
    const std::int64_t stride[3] = {1, s.lattice_dim[0], s.lattice_dim[0] * s.lattice_dim[1]};
    for (std::size_t i = 0; i < nc; ++i)
      for (std::size_t a = 0; a < 3; ++a) {
        const auto nb = static_cast<std::size_t>(static_cast<std::int64_t>(s.corner_pos[i]) + stride[a]);
        if (nb >= index.size() || index[nb] == kNone) continue;
        const auto j = static_cast<int>(index[nb]);
        const int ii = static_cast<int>(i);
        t.emplace_back(ii, ii, lambda);
        t.emplace_back(j, j, lambda);
        t.emplace_back(ii, j, -lambda);
        t.emplace_back(j, ii, -lambda);
      }
    for (std::size_t i = 0; i < nc; ++i) t.emplace_back(static_cast<int>(i), static_cast<int>(i), 1e-6);
    Eigen::SparseMatrix<double> A(static_cast<int>(nc), static_cast<int>(nc));
    A.setFromTriplets(t.begin(), t.end());
    ldlt.compute(A);
    ok = ldlt.info() == Eigen::Success;
  }
}

std::vector<IVec3> LatticeFit::fit(const InterState& s, const std::vector<IVec3>& positions) const {
  const std::size_t nc = s.corner_pos.size(), n = s.prev.size();
  std::vector<IVec3> out(nc, IVec3{});
  if (!ok) return out;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<int>(nc), 3);
  for (std::size_t v = 0; v < n; ++v)
    for (unsigned c = 0; c < 8; ++c) {
      const double w = weight[v][c];
      for (int a = 0; a < 3; ++a)
        rhs(static_cast<int>(corner[v][c]), a) +=
            w * static_cast<double>(std::int64_t{positions[v][static_cast<std::size_t>(a)]} -
                                    s.prev[v][static_cast<std::size_t>(a)]);
    }
  const Eigen::MatrixXd x = ldlt.solve(rhs);
  const std::int64_t lim_units = kMaxLatticeValue / s.lattice_unit;  // the decoder's integer bound
  const double lim = static_cast<double>(lim_units);
  for (std::size_t i = 0; i < nc; ++i)
    for (int a = 0; a < 3; ++a) {
      const double value = std::round(x(static_cast<int>(i), a) / static_cast<double>(s.lattice_unit));
      out[i][static_cast<std::size_t>(a)] =
          static_cast<std::int32_t>(std::isfinite(value) ? std::clamp(value, -lim, lim) : 0.0);
    }
  return out;
}

}  // namespace tempomesh::codec
