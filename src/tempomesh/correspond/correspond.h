// Correspondences between a key frame and a target frame (the paper's
// Section 3.4): six extreme points, a rigid or similarity alignment, and dense
// closest-point pairs with bad-pair rejection and robust weights.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/spatial/bvh.h"

#include <array>
#include <cstdint>
#include <vector>

namespace tempomesh {

/// p -> s R p + t.
struct Similarity {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double scale = 1.0;
  Vec3 translation = Vec3::Zero();
  [[nodiscard]] Vec3 apply(const Vec3& p) const { return scale * (rotation * p) + translation; }
  [[nodiscard]] Vec3 apply_normal(const Vec3& n) const { return rotation * n; }
};

/// The vertices farthest along -x, +x, -y, +y, -z, +z of a frame of axes
/// (by default the principal axes of the vertex cloud, largest spread first).
struct ExtremePoints {
  std::array<std::uint32_t, 6> vertex{};
  std::array<Vec3, 6> point;
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  ///< Columns: the axes used.
  Vec3 centroid = Vec3::Zero();
};
ExtremePoints extreme_points(const Mesh& mesh);
/// Extremes of `mesh` along given axes (columns), e.g. a key frame's, so that
/// the six points of two frames pair up.
ExtremePoints extreme_points(const Mesh& mesh, const Eigen::Matrix3d& axes);
/// Sum of the distances between the six pairs (the paper's key-frame measure).
double extreme_distance_sum(const ExtremePoints& a, const ExtremePoints& b);

/// Least-squares rigid (or similarity) transform taking `from[i]` to `to[i]`
/// with weights (Umeyama 1991); reflection-free. Throws MeshError on fewer than 3 pairs.
Similarity fit_similarity(const std::vector<Vec3>& from, const std::vector<Vec3>& to,
                          const std::vector<double>& weight, bool with_scale);

/// Point-to-point ICP from `start`: each round pairs the transformed points with
/// their closest target points, leaves out pairs beyond three times the median
/// distance, and fits the transform anew (Umeyama) from `points` to those
/// partners; stops after `iterations` or when the transform stops changing.
/// Returns the transform taking `points` onto the target. `scale` is the
/// points' size, for the stopping test (translation relative to it).
Similarity refine_icp(const std::vector<Vec3>& points, const TriangleBvh& target, const Similarity& start,
                      int iterations, bool with_scale, double scale);

/// Options for `align`.
struct AlignOptions {
  bool with_scale = false;     ///< Similarity instead of rigid. Default off.
  int icp_iterations = 30;     ///< Refinement rounds after the initial guess. Default 30.
  std::size_t samples = 3000;  ///< Source vertices used (evenly strided). Default 3000.
};

/// Result of `align`.
struct Alignment {
  Similarity transform;
  double rms = 0.0;   ///< RMS closest-point distance of the used samples after alignment.
  int candidate = 0;  ///< Which of the four axis-sign choices won (0 = axes as they are).
};

/// Aligns `source` to `target`: the principal axes of both give four proper
/// rotations (the axes' signs are ambiguous), the one whose closest-point
/// distance is smallest wins, then point-to-point ICP with trimmed pairs refines it.
Alignment align(const Mesh& source, const Mesh& target, const TriangleBvh& target_bvh,
                const AlignOptions& options = {});

/// Options for `correspond`. Lengths in mesh units, angles in degrees.
struct CorrespondOptions {
  /// Pairs farther apart than this are rejected; 0: no limit.
  double max_distance = 0.0;
  /// Pairs whose normals differ by more than this are rejected. Default 60.
  double max_normal_angle = 60.0;
  /// When several source points land on one target vertex, those farther than
  /// `claim_ratio` times the nearest claimant's distance (plus `max_distance`/20) are rejected. Default 2; 0
  /// turns it off.
  double claim_ratio = 2.0;
  /// Welsch weight scale: w = exp(-d^2 / (2 sigma^2)); 0 gives every kept pair weight 1.
  double sigma = 0.0;
};

/// Dense pairs from source points to their closest points on the target.
struct Correspondences {
  std::vector<std::uint32_t> source;  ///< Index into the source points.
  std::vector<Vec3> target;           ///< Closest point on the target.
  std::vector<Vec3> normal;           ///< Unit normal of the target face there.
  std::vector<double> weight;
  std::size_t rejected_distance = 0, rejected_normal = 0, rejected_claim = 0;
  [[nodiscard]] std::size_t size() const { return source.size(); }
};

/// Closest-point pairs with bad-pair rejection; points with no valid partner
/// stay unconnected (absent). `source_normals` may be empty (no normal test).
/// `target_face_normals` are the target's unit face normals (face_normals()).
/// `nearest_faces`, when given, holds a target face per source point that
/// bounds its search (`TriangleBvh::closest_bounded`; UINT32_MAX: none;
/// resized and filled with none when its size is not the points'), and gets
/// each point's nearest face: calls that pair points which moved a little
/// since the last call with the same target run faster, with the same result.
/// Parallel over points.
Correspondences correspond(const std::vector<Vec3>& source_points, const std::vector<Vec3>& source_normals,
                           const Mesh& target, const TriangleBvh& target_bvh,
                           const std::vector<Vec3>& target_face_normals,
                           const CorrespondOptions& options = {},
                           std::vector<std::uint32_t>* nearest_faces = nullptr);

}  // namespace tempomesh
