#include "tempomesh/correspond/correspond.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/parallel.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace tempomesh {
namespace {

/// Principal axes of a point cloud (columns, largest spread first, right-handed) and its centroid.
std::pair<Eigen::Matrix3d, Vec3> principal_axes(const std::vector<Vec3>& p) {
  Vec3 c = Vec3::Zero();
  for (const Vec3& x : p) c += x;
  c /= static_cast<double>(std::max<std::size_t>(1, p.size()));
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& x : p) cov += (x - c) * (x - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Matrix3d axes;
  for (int k = 0; k < 3; ++k) axes.col(k) = eig.eigenvectors().col(2 - k);  // descending eigenvalues
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  return {axes, c};
}

std::vector<std::uint32_t> strided(std::size_t n, std::size_t count) {
  std::vector<std::uint32_t> out;
  const std::size_t step = std::max<std::size_t>(1, n / std::max<std::size_t>(1, count));
  for (std::size_t i = 0; i < n; i += step) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

}  // namespace

ExtremePoints extreme_points(const Mesh& mesh, const Eigen::Matrix3d& axes) {
  if (mesh.positions.empty()) throw MeshError("extreme points: the mesh has no vertices");
  ExtremePoints e;
  e.axes = axes;
  for (const Vec3& x : mesh.positions) e.centroid += x;
  e.centroid /= static_cast<double>(mesh.positions.size());
  std::array<double, 6> best;
  best.fill(std::numeric_limits<double>::infinity());
  for (std::uint32_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3 d = axes.transpose() * (mesh.positions[v] - e.centroid);
    for (int k = 0; k < 3; ++k) {
      for (int s = 0; s < 2; ++s) {
        const double key = s == 0 ? d[k] : -d[k];  // smallest coordinate for -axis, largest for +axis
        const std::size_t slot = 2 * static_cast<std::size_t>(k) + static_cast<std::size_t>(s);
        if (key < best[slot]) {
          best[slot] = key;
          e.vertex[slot] = v;
        }
      }
    }
  }
  for (std::size_t i = 0; i < 6; ++i) e.point[i] = mesh.positions[e.vertex[i]];
  return e;
}

ExtremePoints extreme_points(const Mesh& mesh) {
  if (mesh.positions.empty()) throw MeshError("extreme points: the mesh has no vertices");
  return extreme_points(mesh, principal_axes(mesh.positions).first);
}

double extreme_distance_sum(const ExtremePoints& a, const ExtremePoints& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < 6; ++i) sum += (a.point[i] - b.point[i]).norm();
  return sum;
}

Similarity fit_similarity(const std::vector<Vec3>& from, const std::vector<Vec3>& to,
                          const std::vector<double>& weight, bool with_scale) {
  if (from.size() != to.size() || (!weight.empty() && weight.size() != from.size()))
    throw MeshError("fit_similarity: point lists differ in length");
  double wsum = 0.0;
  Vec3 cf = Vec3::Zero(), ct = Vec3::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) {
    const double w = weight.empty() ? 1.0 : weight[i];
    wsum += w;
    cf += w * from[i];
    ct += w * to[i];
  }
  if (from.size() < 3 || !(wsum > 0)) throw MeshError("fit_similarity: fewer than three weighted pairs");
  cf /= wsum;
  ct /= wsum;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var = 0.0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const double w = weight.empty() ? 1.0 : weight[i];
    cov += w * (to[i] - ct) * (from[i] - cf).transpose();
    var += w * (from[i] - cf).squaredNorm();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;  // no reflection
  Similarity s;
  s.rotation = svd.matrixU() * d * svd.matrixV().transpose();
  const Vec3& sv = svd.singularValues();
  s.scale = with_scale && var > 0 ? (sv[0] + sv[1] + d(2, 2) * sv[2]) / var : 1.0;
  s.translation = ct - s.scale * (s.rotation * cf);
  return s;
}

Similarity refine_icp(const std::vector<Vec3>& points, const TriangleBvh& target, const Similarity& start,
                      int iterations, bool with_scale, double scale) {
  Similarity s = start;
  if (points.size() < 3) return s;
  std::vector<Vec3> to(points.size());
  std::vector<double> dist(points.size()), w(points.size());
  // Each point's face of the round before, which bounds its next search (faster; the same answer).
  std::vector<std::uint32_t> face(points.size(), UINT32_MAX);
  for (int it = 0; it < iterations; ++it) {
    parallel_for(points.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        const ClosestPoint c = target.closest_bounded(s.apply(points[i]), face[i]);
        face[i] = c.face;
        to[i] = c.point;
        dist[i] = c.distance;
      }
    });
    std::vector<double> d = dist;
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    const double cut = 3.0 * d[d.size() / 2] + 1e-300;
    for (std::size_t i = 0; i < dist.size(); ++i) w[i] = dist[i] <= cut ? 1.0 : 0.0;
    const Similarity next = fit_similarity(points, to, w, with_scale);
    const double change = (next.rotation - s.rotation).norm() + std::abs(next.scale - s.scale) +
                          (next.translation - s.translation).norm() / (scale + 1e-300);
    s = next;
    if (change < 1e-9) break;
  }
  return s;
}

Alignment align(const Mesh& source, const Mesh& target, const TriangleBvh& target_bvh,
                const AlignOptions& options) {
  if (source.positions.size() < 3 || target.positions.size() < 3)
    throw MeshError("align: meshes need at least three vertices");
  const auto [as, cs] = principal_axes(source.positions);
  const auto [at, ct] = principal_axes(target.positions);
  auto spread = [](const std::vector<Vec3>& p, const Vec3& c) {
    double v = 0.0;
    for (const Vec3& x : p) v += (x - c).squaredNorm();
    return std::sqrt(v / static_cast<double>(p.size()));
  };
  const double scale = options.with_scale ? spread(target.positions, ct) / spread(source.positions, cs) : 1.0;
  const std::vector<std::uint32_t> idx = strided(source.positions.size(), options.samples);
  std::vector<Vec3> from(idx.size()), to(idx.size());
  std::vector<double> dist(idx.size()), w(idx.size());
  auto closest_all = [&](const Similarity& s) {
    parallel_for(idx.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        from[i] = source.positions[idx[i]];
        const ClosestPoint c = target_bvh.closest(s.apply(from[i]));
        to[i] = c.point;
        dist[i] = c.distance;
      }
    });
  };
  auto trimmed_mean = [&] {
    std::vector<double> d = dist;
    const std::size_t keep = std::max<std::size_t>(1, d.size() * 9 / 10);
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(keep - 1), d.end());
    double sum = 0.0;
    for (std::size_t i = 0; i < d.size(); ++i) sum += d[i] <= d[keep - 1] ? d[i] : 0.0;
    return sum / static_cast<double>(keep);
  };
  Alignment best;
  double best_score = std::numeric_limits<double>::infinity();
  // The four proper rotations mapping source axes to target axes up to sign.
  const int signs[4][3] = {{1, 1, 1}, {-1, -1, 1}, {-1, 1, -1}, {1, -1, -1}};
  for (int c = 0; c < 4; ++c) {
    Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
    for (int k = 0; k < 3; ++k) flip(k, k) = signs[c][k];
    Similarity s;
    s.rotation = at * flip * as.transpose();
    s.scale = scale;
    s.translation = ct - scale * (s.rotation * cs);
    closest_all(s);
    const double score = trimmed_mean();
    if (score < best_score) {
      best_score = score;
      best.transform = s;
      best.candidate = c;
    }
  }
  for (std::size_t i = 0; i < idx.size(); ++i) from[i] = source.positions[idx[i]];
  best.transform = refine_icp(from, target_bvh, best.transform, options.icp_iterations, options.with_scale,
                              spread(source.positions, cs));
  closest_all(best.transform);
  double sq = 0.0;
  for (double x : dist) sq += x * x;
  best.rms = std::sqrt(sq / static_cast<double>(dist.size()));
  return best;
}

Correspondences correspond(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                           const Mesh& target, const TriangleBvh& bvh,
                           const std::vector<Vec3>& target_face_normals, const CorrespondOptions& o,
                           std::vector<std::uint32_t>* nearest_faces) {
  if (!normals.empty() && normals.size() != points.size())
    throw MeshError("correspond: normals and points differ in count");
  if (target_face_normals.size() != target.faces.size())
    throw MeshError("correspond: one target face normal per face needed");
  const std::size_t n = points.size();
  std::vector<ClosestPoint> hit(n);
  if (nearest_faces && nearest_faces->size() != n) nearest_faces->assign(n, UINT32_MAX);
  parallel_for(n, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      hit[i] = bvh.closest_bounded(points[i], nearest_faces ? (*nearest_faces)[i] : UINT32_MAX);
      if (nearest_faces) (*nearest_faces)[i] = hit[i].face;
    }
  });
  const double cos_max = std::cos(o.max_normal_angle * std::numbers::pi / 180.0);
  enum : std::uint8_t { kKept, kFar, kNormal, kClaim };
  std::vector<std::uint8_t> state(n, kKept);
  std::vector<std::uint32_t> claim(n, UINT32_MAX);  // the target vertex each pair lands nearest to
  for (std::size_t i = 0; i < n; ++i) {
    const ClosestPoint& c = hit[i];
    if (!std::isfinite(c.distance) || (o.max_distance > 0 && c.distance > o.max_distance)) {
      state[i] = kFar;
      continue;
    }
    if (!normals.empty() && o.max_normal_angle < 180.0 &&
        normals[i].dot(target_face_normals[c.face]) < cos_max) {
      state[i] = kNormal;
      continue;
    }
    int k = 0;
    c.barycentric.maxCoeff(&k);
    claim[i] = target.faces[c.face][static_cast<std::size_t>(k)];
  }
  if (o.claim_ratio > 0) {
    // Several source points on one target vertex: the nearest keeps it; clearly farther ones are bad pairs.
    std::vector<std::uint32_t> order;
    for (std::uint32_t i = 0; i < n; ++i) {
      if (state[i] == kKept) order.push_back(i);
    }
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return claim[a] < claim[b] || (claim[a] == claim[b] && hit[a].distance < hit[b].distance);
    });
    const double slack = o.max_distance > 0 ? o.max_distance / 20.0 : 0.0;
    for (std::size_t i = 0; i < order.size();) {
      std::size_t j = i + 1;
      while (j < order.size() && claim[order[j]] == claim[order[i]]) {
        if (hit[order[j]].distance > o.claim_ratio * hit[order[i]].distance + slack) state[order[j]] = kClaim;
        ++j;
      }
      i = j;
    }
  }
  Correspondences out;
  for (std::uint32_t i = 0; i < n; ++i) {
    switch (state[i]) {
      case kFar:
        ++out.rejected_distance;
        continue;
      case kNormal:
        ++out.rejected_normal;
        continue;
      case kClaim:
        ++out.rejected_claim;
        continue;
      default:
        break;
    }
    const ClosestPoint& c = hit[i];
    out.source.push_back(i);
    out.target.push_back(c.point);
    out.normal.push_back(target_face_normals[c.face]);
    out.weight.push_back(o.sigma > 0 ? std::exp(-c.distance * c.distance / (2 * o.sigma * o.sigma)) : 1.0);
  }
  return out;
}

}  // namespace tempomesh
