// The encoder's least-squares fit of an inter frame's lattice motion:
// minimise sum_v |d_v - W_v D|^2 + lambda |grad D|^2 over the corner motions
// D, where d_v is vertex v's motion since the last frame and W_v its
// trilinear weights. The normal equations depend on the key only, so they are
// factorised once per segment. Encoder only (Eigen's sparse Cholesky); private
// to the codec (not installed).
#pragma once

#include "tempomesh/codec/detail/inter_state.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <array>
#include <cstdint>
#include <vector>

namespace tempomesh::codec {

struct LatticeFit {
  /// Sets up and factorises the normal equations of the key in `state`.
  explicit LatticeFit(const InterState& state);
  /// The corner motions (lattice units, coded order; clamped to the format's
  /// range) that best explain `positions` against `state.prev`; all zero when
  /// the factorisation failed.
  [[nodiscard]] std::vector<IVec3> fit(const InterState& state, const std::vector<IVec3>& positions) const;

  std::vector<std::array<std::uint32_t, 8>> corner;  // each vertex's corners, coded order
  std::vector<std::array<double, 8>> weight;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  bool ok = false;
};

}  // namespace tempomesh::codec
