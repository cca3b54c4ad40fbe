#include "tempomesh/deform/detail/deformer.h"

#include "tempomesh/core/error.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace tempomesh {
namespace {

Eigen::Matrix3d skew(const Vec3& u) {
  Eigen::Matrix3d s;
  s << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  return s;
}

}  // namespace

/// The energy the Gauss-Newton step lowers, for fixed pairs: data (point-to-plane
/// and point-to-point shares) plus lambda times the graph's rigidity.
double KeyFrameDeformer::Impl::energy(const Correspondences& pairs, double lambda) const {
  std::vector<double> part(pairs.size(), 0.0);
  const double alpha = o.point_to_plane;
  parallel_for(pairs.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const std::uint32_t v = pairs.source[i];
      if (!moves(v)) continue;
      const Vec3 r = deformed(v) - pairs.target[i];
      const double rn = pairs.normal[i].dot(r);
      const double a = pairs.normal[i].squaredNorm() > 0 ? alpha : 0.0;  // landmarks: point to point
      part[i] = pairs.weight[i] * (a * rn * rn + (1.0 - a) * r.squaredNorm());
    }
  });
  double sum = 0.0;
  for (double x : part) sum += x;
  for (std::uint32_t j = 0; j < g.size(); ++j)
    for (std::uint32_t l : neighbours[j])
      sum += lambda * (R[j] * (g[l] - g[j]) + g[j] + t[j] - g[l] - t[l]).squaredNorm();
  return sum;
}

/// The Gauss-Newton system at the current state for fixed pairs: the
/// gradient side `rhs` (-J^T r) and, with `matrix`, the normal matrix J^T J
/// into H's lower triangle (its diagonal kept in `diag`).
void KeyFrameDeformer::Impl::assemble(const Correspondences& pairs, double lambda, bool matrix) {
  using Mat7 = Eigen::Matrix<double, P, P>;
  using Mat37 = Eigen::Matrix<double, 3, P>;
  using Mat73 = Eigen::Matrix<double, P, 3>;
  const std::size_t m = g.size();
  const auto kk = static_cast<std::size_t>(k);
  double* val = H.valuePtr();
  if (matrix) std::fill(val, val + H.nonZeros(), 0.0);
  rhs.setZero(static_cast<Eigen::Index>(P * m));
  auto add_block = [&](std::size_t block, const Mat7& A) {
    const std::uint32_t* sl = &block_slot[block * P];
    for (int b = 0; b < P; ++b) {
      double* col = val + sl[b];
      for (int a = 0; a < P; ++a) col[a] += A(a, b);
    }
  };
  // d(R_j u + ...) for R_j <- exp(s) exp([w]x) R_j, t_j <- t_j + dt: -[R_j u]x w + R_j u s + dt.
  auto jacobian = [](const Vec3& u) {
    Mat37 J;
    J.block<3, 3>(0, 0) = -skew(u);
    J.col(3) = u;
    J.block<3, 3>(0, 4).setIdentity();
    return J;
  };
  const double alpha = o.point_to_plane;
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  Mat37 J[8];  // at most 8 nodes per vertex
  Mat73 A[8];
  std::uint32_t node[8];
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::uint32_t v = pairs.source[i];
    if (!moves(v) || !(pairs.weight[i] > 0)) continue;
    const Vec3& nrm = pairs.normal[i];
    const double al = nrm.squaredNorm() > 0 ? alpha : 0.0;  // landmarks (no normal): point to point
    const Eigen::Matrix3d Wp = pairs.weight[i] * (al * nrm * nrm.transpose() + (1.0 - al) * I3);
    const Vec3 r = deformed(v) - pairs.target[i];
    const Vec3 Wr = Wp * r;
    const Vec3& p = key.positions[v];
    for (std::size_t a = 0; a < kk; ++a) {
      const double w = weight_of[v * kk + a];
      node[a] = node_of[v * kk + a];
      if (w == 0) {
        J[a].setZero();
        continue;
      }
      J[a] = w * jacobian(R[node[a]] * (p - g[node[a]]));
      rhs.segment<P>(unknown(node[a])) -= J[a].transpose() * Wr;
      if (matrix) A[a] = J[a].transpose() * Wp;
    }
    if (!matrix) continue;
    for (std::size_t a = 0; a < kk; ++a) {
      if (weight_of[v * kk + a] == 0) continue;
      for (std::size_t b = 0; b < kk; ++b) {
        if (weight_of[v * kk + b] == 0 || node[a] < node[b]) continue;
        add_block(data_block[(v * kk + a) * kk + b], A[a] * J[b]);
      }
    }
  }
  // Rigidity: for each node pair (j, l), R_j (g_l - g_j) + g_j + t_j should be g_l + t_l.
  for (std::uint32_t j = 0; j < m; ++j) {
    for (std::uint32_t e = edge_first[j]; e < edge_first[j + 1]; ++e) {
      const std::uint32_t l = neighbours[j][e - edge_first[j]];
      const Vec3 u = R[j] * (g[l] - g[j]);
      const Vec3 r = u + g[j] + t[j] - g[l] - t[l];
      const Mat37 Jj = jacobian(u);  // and -I on t_l
      rhs.segment<P>(unknown(j)) -= lambda * Jj.transpose() * r;
      rhs.segment<3>(unknown(l) + 4) += lambda * r;
      if (!matrix) continue;
      add_block(j, lambda * Jj.transpose() * Jj);
      Mat7 Ll = Mat7::Zero();
      Ll.block<3, 3>(4, 4) = lambda * I3;
      add_block(l, Ll);
      Mat7 C = Mat7::Zero();  // block (j, l): lambda Jj^T (-I) in l's translation columns
      C.block<P, 3>(0, 4) = -lambda * Jj.transpose();
      if (j > l)
        add_block(edge_block[e], C);
      else
        add_block(edge_block[e], C.transpose());
    }
  }
  if (matrix) {
    diag.resize(P * m);
    for (std::uint32_t j = 0; j < m; ++j)
      for (std::uint32_t a = 0; a < P; ++a) diag[P * j + a] = val[block_slot[j * P + a] + a];
  }
}

/// Factorises H with its diagonal raised by `damping` (Levenberg-Marquardt).
void KeyFrameDeformer::Impl::factorize(double damping, double lambda) {
  double* val = H.valuePtr();
  for (std::uint32_t j = 0; j < g.size(); ++j)
    for (std::uint32_t a = 0; a < P; ++a)
      val[block_slot[j * P + a] + a] = diag[P * j + a] * (1.0 + damping) + 1e-9 * (1.0 + lambda);
  node_solver.factorize(H);
  if (node_solver.info() != Eigen::Success)
    throw MeshError("deform: the graph system could not be factorised");
}

/// One damped Gauss-Newton (Levenberg-Marquardt) step on the node
/// rotations, scales and translations for fixed pairs; returns how far the
/// nodes moved (RMS, rotations counted over one node spacing). With `fresh`
/// false the last factorisation is reused (the pairs and rotations change
/// little from round to round), and rebuilt only if its step does not
/// lower the energy.
double KeyFrameDeformer::Impl::gauss_newton_step(const Correspondences& pairs, double lambda, double& damping,
                                                 bool fresh) {
  using Vec7 = Eigen::Matrix<double, P, 1>;
  const std::size_t m = g.size();
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  assemble(pairs, lambda, fresh);
  if (fresh) factorize(damping, lambda);
  const double before = energy(pairs, lambda);
  const std::vector<Eigen::Matrix3d> R0 = R;
  const std::vector<double> s0 = scale;
  const std::vector<Vec3> t0 = t;
  for (int attempt = 0; attempt < 6; ++attempt) {
    const Eigen::VectorXd delta = node_solver.solve(rhs);
    if (!delta.allFinite()) throw MeshError("deform: the graph solve diverged");
    double moved2 = 0.0;
    for (std::uint32_t j = 0; j < m; ++j) {
      const Vec7 dj = delta.segment<P>(unknown(j));
      const Vec3 w = dj.head<3>();
      const double angle = w.norm();
      const Eigen::Matrix3d rot = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : I3;
      const double s1 = std::clamp(s0[j] * std::exp(dj[3]), 0.5 * base_scale, 2.0 * base_scale);
      const Eigen::Quaterniond q(rot * (R0[j] / s0[j]));
      R[j] = s1 * q.normalized().toRotationMatrix();
      scale[j] = s1;
      t[j] = t0[j] + dj.tail<3>();
      moved2 += dj.tail<3>().squaredNorm() + spacing * spacing * (w.squaredNorm() + dj[3] * dj[3]);
    }
    const double after = energy(pairs, lambda);
    if (after <= before) {
      last_gain = before > 0 ? (before - after) / before : 0.0;
      damping = std::max(damping / 3.0, 1e-6);
      return std::sqrt(moved2 / static_cast<double>(std::max<std::size_t>(1, m)));
    }
    R = R0;
    scale = s0;
    t = t0;
    if (fresh) {
      damping *= 10.0;
    } else {
      assemble(pairs, lambda, true);
      fresh = true;
    }
    factorize(damping, lambda);
  }
  last_gain = 0.0;
  return 0.0;  // no step lowers the energy: converged as far as these pairs go
}

}  // namespace tempomesh
