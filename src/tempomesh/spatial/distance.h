// Distances from points to a surface: CloudCompare's cloud-to-mesh (C2M)
// distance, and the statistics every stage reports of a list of distances.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/spatial/bvh.h"

#include <cstddef>
#include <vector>

namespace tempomesh {

/// Statistics of a list of (possibly signed) distances, in mesh units.
struct DistanceStats {
  std::size_t count = 0;
  double mean = 0.0;      ///< Mean of the signed values.
  double stddev = 0.0;    ///< Population standard deviation of the signed values.
  double mean_abs = 0.0;  ///< Mean of |d|.
  double rms = 0.0;       ///< sqrt(mean of d^2).
  double max_abs = 0.0;   ///< Largest |d|.
  /// The 99.9th percentile of |d| (nearest rank: the smallest value that at least 99.9 % of
  /// them do not exceed): the worst but for one in a thousand, a lagging part's size where the
  /// largest may be one stray vertex.
  double p999_abs = 0.0;
};
DistanceStats distance_stats(const std::vector<double>& distances);
/// The `q` quantile (0..1) of |d| by nearest rank: the smallest magnitude that at least a share
/// `q` of them do not exceed (`DistanceStats::p999_abs` is q = 0.999); 0 when empty.
double percentile_abs(const std::vector<double>& distances, double q);
/// The share of `distances` (0..1) whose magnitude exceeds `bound`.
double share_beyond(const std::vector<double>& distances, double bound);
/// The lag checks' rule (`encode`'s and `eval`'s): a frame lags when more than this share of its
/// vertices lie beyond the lag bound (one in a thousand: its 99.9th percentile beyond it).
inline constexpr double kLaggingShare = 0.001;

/// Cloud-to-mesh distance as CloudCompare's C2M computes it.
struct CloudToMesh {
  std::vector<double> distances;  ///< Per query point, signed by the reference's normals (+ outside).
  DistanceStats stats;
};
/// How a cloud-to-mesh distance gets its sign.
enum class SignRule {
  nearest_face,   ///< The normal of the nearest triangle, as CloudCompare's C2M does (default).
  pseudo_normal,  ///< The angle-weighted pseudo-normal of the nearest face, edge or vertex: exact
                  ///< inside/outside.
};

/// Distance from every point to the nearest point on `reference`'s triangles,
/// signed by `rule` (+ on the side the normals point to). Parallel over points.
/// Throws MeshError when the reference has no faces.
CloudToMesh cloud_to_mesh(const std::vector<Vec3>& points, const TriangleBvh& reference,
                          SignRule rule = SignRule::nearest_face);

}  // namespace tempomesh
