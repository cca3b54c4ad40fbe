// Accuracy metrics: symmetric surface distance, MPEG D1/D2 PSNR, and
// correspondence error against ground truth; with CloudCompare's cloud-to-mesh
// distance (spatial/distance.h) in one `compare` call.
#pragma once

#include "tempomesh/core/mesh.h"
#include "tempomesh/spatial/bvh.h"
#include "tempomesh/spatial/distance.h"
#include "tempomesh/spatial/sampling.h"

#include <limits>
#include <optional>
#include <utility>
#include <vector>

namespace tempomesh {

/// Distances between two surfaces, both densely sampled, measured both ways.
struct SurfaceDistance {
  std::size_t ref_samples = 0, test_samples = 0;
  double mean_test_to_ref = 0.0, mean_ref_to_test = 0.0;
  double rms_test_to_ref = 0.0, rms_ref_to_test = 0.0;
  double max_test_to_ref = 0.0, max_ref_to_test = 0.0;
  [[nodiscard]] double mean() const { return 0.5 * (mean_test_to_ref + mean_ref_to_test); }
  [[nodiscard]] double rms() const;
  [[nodiscard]] double hausdorff() const { return std::max(max_test_to_ref, max_ref_to_test); }
  /// Point-to-surface PSNR, dB: 10 log10(3 peak^2 / rms^2) of the worse
  /// direction, each sample's distance to the other *surface* (not to its
  /// nearest sample), so it has no sampling floor; +inf when both rms are 0.
  [[nodiscard]] double psnr(double peak) const;
};

/// MPEG-style point-cloud PSNR over surface samples (pc_error's D1 and D2).
struct Psnr {
  double mse_test_to_ref = 0.0;  ///< Mean squared error of test samples against reference samples.
  double mse_ref_to_test = 0.0;
  double mse = 0.0;   ///< The worse (larger) direction.
  double psnr = 0.0;  ///< 10 log10(3 peak^2 / mse), dB; +inf when mse is 0.
  /// The sampling floor, dB (D1 only; NaN for D2): the PSNR two independent
  /// samplings of one surface get, 10 log10(3 peak^2 pi rho) with rho the
  /// searched cloud's samples per unit area (a uniform sample's squared
  /// distance to the nearest of another uniform sampling of the surface
  /// averages 1 / (pi rho)), of the direction whose floor is lower. The
  /// samples are stratified by face, so a real floor lies up to about 0.6 dB
  /// above the estimate (0.14 dB on a Liam frame at 1M samples). A figure
  /// near it measures the sampling, not the meshes: use more samples, or the
  /// point-to-surface PSNR (SurfaceDistance::psnr). D2 (point to plane) has a
  /// far higher floor, set by the surface's curvature; it is not estimated.
  double floor = std::numeric_limits<double>::quiet_NaN();
};

/// The D1 sampling floor (Psnr::floor), dB, of clouds of `ref_samples` over
/// `ref_area` and `test_samples` over `test_area` (squared mesh units).
double d1_sampling_floor(std::size_t ref_samples, double ref_area, std::size_t test_samples, double test_area,
                         double peak);

/// Options for `compare`.
struct CompareOptions {
  SamplingOptions sampling;  ///< Surface samples per mesh (same options for both; deterministic).
  double peak = 0.0;         ///< PSNR peak; 0 means the reference's bounding-box diagonal.
  bool surface = true;       ///< Compute the symmetric surface distance and D1/D2 (needs sampling).
  SignRule sign = SignRule::nearest_face;  ///< Sign of the C2M distances.
  /// `evaluate_sequence`: also the colour error (eval/colour.h, with `sampling`)
  /// of frames whose reference and test both name a texture. Default on.
  bool colour = true;
  /// `evaluate_sequence`'s lag check (FrameEvaluation::lagging): a test vertex farther than this
  /// from the reference surface lags (mesh units); 0: 0.1 % of the reference frame's diagonal
  /// (four of a stream's default tolerances; `tempomesh eval` gives a stream four of its own).
  double lag_bound = 0.0;
};

/// Everything `compare` measures for one (reference, test) pair.
struct Comparison {
  double ref_diagonal = 0.0;  ///< Bounding-box diagonal of the reference, the unit of every "fraction".
  double peak = 0.0;
  CloudToMesh c2m;  ///< Test vertices to the reference surface.
  std::optional<SurfaceDistance> surface;
  std::optional<Psnr> d1, d2;
  std::optional<DistanceStats> correspondence;  ///< When ground truth is given.
};

/// Compares `test` against `reference`. With `ground_truth` (a mesh whose
/// vertex i is where test vertex i should be), also the correspondence error.
/// Throws MeshError on an empty mesh or a ground truth of the wrong size.
Comparison compare(const Mesh& reference, const Mesh& test, const CompareOptions& options = {},
                   const Mesh* ground_truth = nullptr);

/// D1 and D2 PSNR alone (what `compare` reports in `d1`, `d2`), without the
/// C2M and surface distances; `peak` 0: the reference's bounding-box diagonal.
std::pair<Psnr, Psnr> point_cloud_psnr(const Mesh& reference, const Mesh& test,
                                       const SamplingOptions& sampling = {}, double peak = 0.0);

/// Distances |test_i - truth_i|: the error of a tracked vertex against where it should be.
/// Two surfaces' distance to each other, both ways (a remesh against its input).
struct TwoWayDistance {
  double mean = 0.0;       ///< Symmetric: the mean of the two directions' means.
  double hausdorff = 0.0;  ///< The larger of the two directions' largest distances.
  double diagonal = 0.0;   ///< The first mesh's bounding-box diagonal.
  double seconds = 0.0;
};

/// How far `b` and `a` are apart: with `samples` 0, each one's vertices against the other's
/// surface (a few tens of milliseconds on a Liam frame; the Hausdorff a lower bound); with N,
/// N surface samples of each (`compare`, as `eval` measures).
TwoWayDistance two_way_distance(const Mesh& a, const Mesh& b, std::size_t samples = 0);

DistanceStats correspondence_error(const std::vector<Vec3>& test, const std::vector<Vec3>& truth);

}  // namespace tempomesh
