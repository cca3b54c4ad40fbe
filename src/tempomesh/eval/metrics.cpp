#include "tempomesh/eval/metrics.h"

#include "tempomesh/core/error.h"
#include "tempomesh/core/geometry.h"
#include "tempomesh/core/parallel.h"
#include "tempomesh/spatial/point_tree.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

namespace tempomesh {
namespace {

/// Squared point-to-point and point-to-plane errors of `from` against its nearest neighbour in `to`.
void nearest_errors(const SurfaceSamples& from, const SurfaceSamples& to, double* mse_point,
                    double* mse_plane) {
  const PointTree tree(to.points);
  std::vector<double> d1(from.points.size()), d2(from.points.size());
  parallel_for(from.points.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const std::size_t idx = tree.nearest(from.points[i]).index;
      const Vec3 err = from.points[i] - to.points[idx];
      d1[i] = err.squaredNorm();
      const double plane = err.dot(to.normals[idx]);
      d2[i] = plane * plane;
    }
  });
  double s1 = 0.0, s2 = 0.0;
  for (std::size_t i = 0; i < d1.size(); ++i) {
    s1 += d1[i];
    s2 += d2[i];
  }
  *mse_point = s1 / static_cast<double>(d1.size());
  *mse_plane = s2 / static_cast<double>(d2.size());
}

Psnr make_psnr(double test_to_ref, double ref_to_test, double peak) {
  Psnr p;
  p.mse_test_to_ref = test_to_ref;
  p.mse_ref_to_test = ref_to_test;
  p.mse = std::max(test_to_ref, ref_to_test);
  p.psnr =
      p.mse > 0.0 ? 10.0 * std::log10(3.0 * peak * peak / p.mse) : std::numeric_limits<double>::infinity();
  return p;
}

/// Unsigned distances from every sample to a surface: mean, RMS and max.
void one_way(const SurfaceSamples& s, const TriangleBvh& to, double* mean, double* rms, double* max) {
  const CloudToMesh c = cloud_to_mesh(s.points, to);
  *mean = c.stats.mean_abs;
  *rms = c.stats.rms;
  *max = c.stats.max_abs;
}

}  // namespace

double SurfaceDistance::rms() const {
  const double a = static_cast<double>(test_samples), b = static_cast<double>(ref_samples);
  if (a + b == 0) return 0.0;
  return std::sqrt((a * rms_test_to_ref * rms_test_to_ref + b * rms_ref_to_test * rms_ref_to_test) / (a + b));
}

double SurfaceDistance::psnr(double peak) const {
  const double worst = std::max(rms_test_to_ref, rms_ref_to_test);
  if (!(worst > 0.0)) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(3.0 * peak * peak / (worst * worst));
}

double d1_sampling_floor(std::size_t ref_samples, double ref_area, std::size_t test_samples, double test_area,
                         double peak) {
  // Test samples search the reference cloud (its density sets that direction's floor), and back.
  const double rho =
      std::min(static_cast<double>(ref_samples) / ref_area, static_cast<double>(test_samples) / test_area);
  if (!(rho > 0.0) || !std::isfinite(rho)) return std::numeric_limits<double>::quiet_NaN();
  return 10.0 * std::log10(3.0 * peak * peak * std::numbers::pi * rho);
}

DistanceStats correspondence_error(const std::vector<Vec3>& test, const std::vector<Vec3>& truth) {
  if (test.size() != truth.size()) {
    throw MeshError(fmt::format("ground truth has {} vertices, the test mesh {}", truth.size(), test.size()));
  }
  std::vector<double> d(test.size());
  for (std::size_t i = 0; i < test.size(); ++i) d[i] = (test[i] - truth[i]).norm();
  return distance_stats(d);
}

std::pair<Psnr, Psnr> point_cloud_psnr(const Mesh& reference, const Mesh& test,
                                       const SamplingOptions& sampling, double peak) {
  if (reference.empty()) throw MeshError("reference mesh is empty");
  if (test.empty()) throw MeshError("test mesh is empty");
  if (!(peak > 0.0)) peak = bounding_box(reference).diagonal();
  const SurfaceSamples ref_s = sample_surface(reference, sampling);
  const SurfaceSamples test_s = sample_surface(test, sampling);
  double p_tr = 0, l_tr = 0, p_rt = 0, l_rt = 0;
  nearest_errors(test_s, ref_s, &p_tr, &l_tr);
  nearest_errors(ref_s, test_s, &p_rt, &l_rt);
  Psnr d1 = make_psnr(p_tr, p_rt, peak);
  d1.floor = d1_sampling_floor(ref_s.points.size(), surface_area(reference), test_s.points.size(),
                               surface_area(test), peak);
  return {d1, make_psnr(l_tr, l_rt, peak)};
}

Comparison compare(const Mesh& reference, const Mesh& test, const CompareOptions& options,
                   const Mesh* ground_truth) {
  if (reference.empty()) throw MeshError("reference mesh is empty");
  if (test.empty()) throw MeshError("test mesh is empty");
  Comparison r;
  r.ref_diagonal = bounding_box(reference).diagonal();
  r.peak = options.peak > 0.0 ? options.peak : r.ref_diagonal;
  const TriangleBvh ref_bvh(reference);
  r.c2m = cloud_to_mesh(test.positions, ref_bvh, options.sign);
  if (options.surface) {
    const TriangleBvh test_bvh(test);
    // One seed for both, as MPEG's metric samples both meshes the same way:
    // a mesh compared with itself gets the same points and zero error.
    const SurfaceSamples ref_s = sample_surface(reference, options.sampling);
    const SurfaceSamples test_s = sample_surface(test, options.sampling);
    SurfaceDistance sd;
    sd.ref_samples = ref_s.points.size();
    sd.test_samples = test_s.points.size();
    one_way(test_s, ref_bvh, &sd.mean_test_to_ref, &sd.rms_test_to_ref, &sd.max_test_to_ref);
    one_way(ref_s, test_bvh, &sd.mean_ref_to_test, &sd.rms_ref_to_test, &sd.max_ref_to_test);
    r.surface = sd;
    double p_tr = 0, l_tr = 0, p_rt = 0, l_rt = 0;
    nearest_errors(test_s, ref_s, &p_tr, &l_tr);
    nearest_errors(ref_s, test_s, &p_rt, &l_rt);
    r.d1 = make_psnr(p_tr, p_rt, r.peak);
    r.d1->floor = d1_sampling_floor(ref_s.points.size(), surface_area(reference), test_s.points.size(),
                                    surface_area(test), r.peak);
    r.d2 = make_psnr(l_tr, l_rt, r.peak);
  }
  if (ground_truth) r.correspondence = correspondence_error(test.positions, ground_truth->positions);
  return r;
}

TwoWayDistance two_way_distance(const Mesh& a, const Mesh& b, std::size_t samples) {
  const auto start = std::chrono::steady_clock::now();
  TwoWayDistance d;
  d.diagonal = bounding_box(a).diagonal();
  if (samples > 0) {
    CompareOptions co;
    co.sampling.count = samples;
    const Comparison c = compare(a, b, co);
    d.mean = c.surface->mean();
    d.hausdorff = c.surface->hausdorff();
  } else {
    const TriangleBvh a_bvh(a, /*signs=*/false), b_bvh(b, /*signs=*/false);
    const DistanceStats ab = cloud_to_mesh(b.positions, a_bvh).stats;
    const DistanceStats ba = cloud_to_mesh(a.positions, b_bvh).stats;
    d.mean = 0.5 * (ab.mean_abs + ba.mean_abs);
    d.hausdorff = std::max(ab.max_abs, ba.max_abs);
  }
  d.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return d;
}

}  // namespace tempomesh
