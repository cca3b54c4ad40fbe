#include "tempomesh/deform/detail/deformer.h"

#include "tempomesh/core/error.h"

#include <cstdint>

namespace tempomesh {

std::size_t KeyFrameDeformer::Impl::fine_fit(const std::vector<Vec3>& graph, std::vector<Vec3>& x,
                                             std::vector<Vec3>& nx, const PairUp& pair_up) {
  const std::size_t n = key.positions.size();
  // Fine fit: per-vertex positions pulled to their pairs, held to the graph's shape by a membrane.
  if (o.fine_iterations > 0) {
    parallel_for(n, [&](std::size_t b, std::size_t e) {
      for (std::size_t v = b; v < e; ++v) nx[v] = deformed_normal(static_cast<std::uint32_t>(v));
    });
    Eigen::MatrixXd y(static_cast<Eigen::Index>(n), 3), b(static_cast<Eigen::Index>(n), 3);
    for (std::size_t v = 0; v < n; ++v) y.row(static_cast<Eigen::Index>(v)) = graph[v].transpose();
    const double mu = o.fine_stiffness;
    const Eigen::MatrixXd Ly = laplacian * y;
    for (int r = 0; r < o.fine_iterations; ++r) {
      const Correspondences& pairs = pair_up(x, nx);
      SparseMatrix A = mu * laplacian;
      b = mu * Ly;
      std::vector<double> wdiag(n, 0.0);
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        const std::uint32_t v = pairs.source[i];
        wdiag[v] = pairs.weight[i];
        b.row(v) += pairs.weight[i] * goal(x[v], pairs.target[i], pairs.normal[i]).transpose();
      }
      for (std::size_t v = 0; v < n; ++v) {
        const double w = wdiag[v] + 1e-6 * mu;  // unpaired vertices follow the membrane
        A.valuePtr()[fine_diag_slot[v]] += w;
        if (wdiag[v] == 0) b.row(static_cast<Eigen::Index>(v)) += 1e-6 * mu * x[v].transpose();
      }
      if (!fine_analyzed) {
        fine_solver.analyzePattern(A);
        fine_analyzed = true;
      }
      fine_solver.factorize(A);
      if (fine_solver.info() != Eigen::Success)
        throw MeshError("deform: the fine fit could not be factorised");
      const Eigen::MatrixXd xs = fine_solver.solve(b);
      for (std::size_t v = 0; v < n; ++v) {
        const Vec3 p = xs.row(static_cast<Eigen::Index>(v)).transpose();
        if (!p.allFinite()) throw MeshError("deform: the fine fit diverged");
        x[v] = p;
      }
    }
  }
  // Faces the fine fit turned over against the graph: their corners and the
  // ring around them are filled in again from the fitted vertices around them,
  // keeping the graph's shape (membrane with the rest held); should folds
  // remain, the region goes back to the graph's positions (a wider one each
  // round, up to 8 rounds: TOSCA cat0 -> cat6 needs 6 where 275 faces folded,
  // and 4 threw the whole fit away), and at last the graph's positions are returned.
  auto count_folds = [&](std::vector<std::uint8_t>* mark) {
    std::size_t folds = 0;
    for (const Tri& f : key.faces) {
      const Vec3 a = (graph[f[1]] - graph[f[0]]).cross(graph[f[2]] - graph[f[0]]);
      const Vec3 b = (x[f[1]] - x[f[0]]).cross(x[f[2]] - x[f[0]]);
      if (a.dot(b) >= 0) continue;
      ++folds;
      if (mark)
        for (std::uint32_t v : f) (*mark)[v] = 1;
    }
    return folds;
  };
  auto widen = [&](std::vector<std::uint8_t>& mark) {
    std::vector<std::uint8_t> wider = mark;
    for (const Tri& f : key.faces) {
      if (mark[f[0]] || mark[f[1]] || mark[f[2]])
        for (std::uint32_t v : f) wider[v] = 1;
    }
    mark.swap(wider);
  };
  std::vector<std::uint8_t> mark(n, 0);
  if (o.fine_iterations > 0 && count_folds(&mark) > 0) {
    widen(mark);
    // Marked vertices: L x = L graph; the others held where the fit put them.
    constexpr double kHold = 1e6;
    SparseMatrix A = laplacian;
    Eigen::MatrixXd y(static_cast<Eigen::Index>(n), 3);
    for (std::size_t v = 0; v < n; ++v) y.row(static_cast<Eigen::Index>(v)) = graph[v].transpose();
    Eigen::MatrixXd b = laplacian * y;
    for (std::size_t v = 0; v < n; ++v) {
      const double w = mark[v] ? 1e-9 : kHold;
      A.valuePtr()[fine_diag_slot[v]] += w;
      b.row(static_cast<Eigen::Index>(v)) += w * (mark[v] ? graph[v] : x[v]).transpose();
    }
    fine_solver.factorize(A);
    if (fine_solver.info() == Eigen::Success) {
      const Eigen::MatrixXd xs = fine_solver.solve(b);
      for (std::size_t v = 0; v < n; ++v) {
        const Vec3 p = xs.row(static_cast<Eigen::Index>(v)).transpose();
        if (mark[v] && p.allFinite()) x[v] = p;
      }
    }
    std::fill(mark.begin(), mark.end(), 0);
  }
  for (int round = 0; round < 8 && count_folds(&mark) > 0; ++round) {
    for (int grow = 0; grow <= round; ++grow) widen(mark);
    for (std::size_t v = 0; v < n; ++v) {
      if (mark[v]) x[v] = graph[v];
    }
  }
  std::size_t folded = count_folds(nullptr);
  if (folded > 0) {
    x = graph;
    folded = 0;
  }
  return folded;
}

}  // namespace tempomesh
